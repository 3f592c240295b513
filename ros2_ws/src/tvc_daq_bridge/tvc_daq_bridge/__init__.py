"""Serial bridge to the PIC18F4550 DAQ of the TVC platform: the protocol codec, the lifecycle bridge node, a DAQ emulator on a pseudo-terminal."""
