"""The gimbal layer: the Gimbal interface, the SimpleBGC codec and driver, and an emulator."""
