"""er50hmi.report package."""
