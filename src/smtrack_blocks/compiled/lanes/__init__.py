"""Runs as SIMD lanes: block kernels over lanes (:mod:`.block_lanes`), a
diagram fused into one lane body (:mod:`.fuse`), the fixed-step lane batch
(:mod:`.batch_kernel`) and the adaptive lane groups
(:mod:`.adaptive_groups`)."""
