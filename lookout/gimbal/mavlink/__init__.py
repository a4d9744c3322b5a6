"""MAVLink gimbal protocol v2 (Gremsy and others, or an autopilot as manager): codec, emulator, driver."""
