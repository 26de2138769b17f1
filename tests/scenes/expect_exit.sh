#!/bin/sh
# expect_exit.sh CODE TEXT COMMAND...: runs COMMAND, passes when it exits with CODE and its stderr contains TEXT.
code=$1; text=$2; shift 2
err=$("$@" 2>&1 >/dev/null); rc=$?
if [ "$rc" -ne "$code" ]; then echo "exit code $rc, expected $code; stderr: $err"; exit 1; fi
case "$err" in *"$text"*) ;; *) echo "stderr lacks '$text': $err"; exit 1;; esac
echo "ok: exit $rc: $err"
