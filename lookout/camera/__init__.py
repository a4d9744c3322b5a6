"""The guide camera: a real one through OpenCV, replays of footage, and a fake."""
