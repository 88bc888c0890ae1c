"""Tests of the battle engines."""
