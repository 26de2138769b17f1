// Exclusive prefix sum over uint32 (wrapping modulo 2^32), in two kernels:
//   prefix_sum_blocks.comp: each workgroup scans PREFIX_SUM_ITEMS_PER_THREAD * workgroup-size consecutive values
//                           (a "block") into the output and writes the block's total to the sums array;
//   prefix_sum_add.comp:    after the block totals are scanned (recursively, by the same two kernels), adds each
//                           block's scanned total to every value of the block.
// The workgroup size is specialization constant 0 (chosen by the host within maxComputeWorkGroupInvocations).
#ifndef WS_SHADERS_SHARED_PREFIX_SUM_H
#define WS_SHADERS_SHARED_PREFIX_SUM_H

#include "shaders/shared/types.h"

WS_BEGIN_NAMESPACE

/// Push constants of both prefix-sum kernels.
struct PrefixSumPush {
    uint count;       ///< values in the bound range (the last block may be partial)
    uint first_block; ///< block index of this dispatch's workgroup 0 within the bound range (dispatch splitting)
    uint pad0;
    uint pad1;
};
WS_CHECK_LAYOUT(PrefixSumPush, 16, 4)
WS_CHECK_OFFSET(PrefixSumPush, count, 0)
WS_CHECK_OFFSET(PrefixSumPush, first_block, 4)
WS_CHECK_OFFSET(PrefixSumPush, pad0, 8)
WS_CHECK_OFFSET(PrefixSumPush, pad1, 12)

/// Values each invocation scans serially; 16 amortises the workgroup barriers (3x faster than 4 on lavapipe).
WS_CONST uint PREFIX_SUM_ITEMS_PER_THREAD = 16u;
WS_CONST uint PREFIX_SUM_MAX_WORKGROUP = 256u; ///< upper bound for the shared-memory arrays

// prefix_sum_blocks.comp
WS_CONST uint PREFIX_SUM_BINDING_INPUT = 0u;  ///< uint[count]
WS_CONST uint PREFIX_SUM_BINDING_OUTPUT = 1u; ///< uint[count], exclusive scan within each block
WS_CONST uint PREFIX_SUM_BINDING_SUMS = 2u;   ///< uint[blocks], total of each block
// prefix_sum_add.comp
WS_CONST uint PREFIX_SUM_BINDING_DATA = 0u;    ///< uint[count], block-local scan, completed in place
WS_CONST uint PREFIX_SUM_BINDING_OFFSETS = 1u; ///< uint[blocks], exclusive scan of the block totals

WS_END_NAMESPACE

#endif
