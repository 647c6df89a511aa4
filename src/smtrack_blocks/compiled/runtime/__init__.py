"""What compiling costs and keeps: numba copies of block functions
(:mod:`.jitting`, :mod:`.jit_options`), the kernel and function caches on
disk (:mod:`.kernel_cache`, :mod:`.function_cache`,
:mod:`.cache_location`) and the line shown while compiling
(:mod:`.compile_notice`)."""
