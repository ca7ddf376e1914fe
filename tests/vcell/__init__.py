"""Tests of er50hmi.vcell, the virtual EtherCAT cell."""
