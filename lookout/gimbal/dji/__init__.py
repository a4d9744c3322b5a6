"""DJI R SDK gimbals (DJI RS 2 / RS 3 / RS 4) over CAN: codec, emulator and driver."""
