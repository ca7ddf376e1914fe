"""Tests of er50hmi.motion (a package so that tests can share helpers)."""
