"""er50hmi.motion package."""
