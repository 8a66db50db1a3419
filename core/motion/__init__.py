"""Dead reckoning: the pipeline from samples to attitude, velocity and position (gravity removal,
integration, zero-velocity updates), gait, distance travelled.
"""
