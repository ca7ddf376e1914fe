"""er50hmi.hmi package."""
