"""Live output over UDP (one JSON message per sample) and its shared key."""
