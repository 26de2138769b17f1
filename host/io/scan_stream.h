#pragma once
// The scan readers streamed: a file handed on in chunks of points, never held whole (io/scan_reader.h's readScanRaw
// is this stream collected into one RawScan, so there is one way to read).

#include "io/scan_reader.h"

#include <filesystem>
#include <functional>

namespace host {

/// Receives one chunk of a streamed scan: RawScan's per-point arrays (xyz and the attributes the file has, the same
/// for every chunk) for the next records in file order; its other fields are empty. It may move from the chunk.
using ScanChunkFn = std::function<Status(RawScan& chunk)>;

/// A scan file streamed in chunks of at most `chunkPoints` records (the reader chosen by extension, as readScanRaw).
/// `head` receives the scan's own fields (source, stations, viewpoint, float32Xyz) before the first chunk, and its
/// warnings and reader-dropped counts (and a far VIEWPOINT reset, as readScanRaw does) after the last. An error from
/// `onChunk` stops the read and is returned. PLY, LAS and XYZ/PTS/TXT are read through a window of a few MB, whatever
/// their size (LAS with colour in two passes: its largest channel decides its scale), E57 page by page; PCD and PTX
/// are still read whole by their readers and then handed on in chunks.
Status streamScanRaw(const std::filesystem::path& path, size_t chunkPoints, RawScan& head, const ScanChunkFn& onChunk);

/// The native streaming readers streamScanRaw uses (without its warnings): records in chunks, as above.
Status streamPlyRaw(const std::filesystem::path& path, size_t chunkPoints, RawScan& head, const ScanChunkFn& onChunk);
Status streamXyzRaw(const std::filesystem::path& path, size_t chunkPoints, RawScan& head, const ScanChunkFn& onChunk);
Status streamE57Raw(const std::filesystem::path& path, size_t chunkPoints, RawScan& head, const ScanChunkFn& onChunk);
Status streamLasRaw(const std::filesystem::path& path, size_t chunkPoints, RawScan& head, const ScanChunkFn& onChunk);

/// Appends a chunk's per-point arrays to `into` (moving them where `into` has none yet), for collecting readers.
void appendChunk(RawScan& into, RawScan& chunk);

} // namespace host
