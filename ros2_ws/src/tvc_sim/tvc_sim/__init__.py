"""Plant simulator of the TVC platform: rigid-body dynamics, PDHV hydraulics, sensors; lock-step and real-time nodes."""
