"""Tests of er50hmi.fieldbus (a package so that tests can share conftest helpers)."""
