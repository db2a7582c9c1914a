"""Bidirectional path tracing (Veach's thesis, ch. 10).

One concept per module: :mod:`.vertex` (the eye and light walks), :mod:`.connect`
(every strategy (s, t)), :mod:`.mis` (the power-heuristic weights), :mod:`.emitters`
(the lights' pdfs), :mod:`.film` (t = 1 splats summed in a fixed order), :mod:`.budget`
(the range of max_depth, memory and compile time checked first), :mod:`.loop` (unbounded depth:
symbolic loops, light vertices in arrays) and :mod:`.integrator` (the Mitsuba integrator ``bdpt``).
"""
