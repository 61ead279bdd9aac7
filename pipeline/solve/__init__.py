"""Solvers behind one interface (``solver``): the problem as a scaled NLP, the best point kept, the stall rule and
``SolveResult``; how a solve ended (``status``: ``Status``); the backends' names (``backends``), IPOPT (``ipopt``)
and the SLSQPs of SciPy and NLopt (``slsqp``); SIGINT handling (``signals``)."""
