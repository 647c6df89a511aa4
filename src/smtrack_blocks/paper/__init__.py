"""The paper on top of the library: its loops (:mod:`.loops`,
:mod:`.enclosing`), scenarios and their numbers (:mod:`.scenarios`),
figures and report (:mod:`.plotting`, :mod:`.report`,
:mod:`.reproduce`), the Fig. 3 loop written as plain ``ct.nlsys`` blocks
(:mod:`.examples`) and compiling its diagrams ahead (:mod:`.warmup`)."""
