"""Helpers the tests share (recordings, foreign-format files, a UDP listener, the shared data);
no tests here.
"""
