"""gaitzmp physics validation in MuJoCo: generated MJCF, inverse dynamics, replay."""
