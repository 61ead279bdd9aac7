"""gaitzmp's physics validation in MuJoCo: the MJCF generated from the body model (``mjcf``), a run directory
with its model (``plan``), MuJoCo's inverse dynamics as an independent ZMP (``inverse``), the forward replay
(``replay``) and its checks (``compare``), the OpenGL backend for headless rendering (``gl``), and what a run
looks like (``report``)."""
