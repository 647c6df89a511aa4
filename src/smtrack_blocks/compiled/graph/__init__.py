"""A diagram read as a graph: its leaves in evaluation order
(:mod:`.analysis`), the signals its switches switch on
(:mod:`.switch_signals`) and the source of its fused kernel
(:mod:`.fused_source`)."""
