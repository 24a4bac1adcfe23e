"""The JetRover controller board over a serial port: its protocol, the backend's devices, an emulator."""
