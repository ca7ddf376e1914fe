"""Who keeps the robot moving: the hold-to-run lease, the client heartbeat, the parent.

Owns the three watchdogs' clocks. The hold-to-run lease (the enabling switch)
lives on the worker's clock (simulated or real), so a lease behaves the same
on simulated time; the client heartbeat and the parent process are real-time
matters (a frozen or dead client). The worker asks each cycle and decides
what stopping means in its state.
"""

from __future__ import annotations

import os
import time

from er50hmi.motion.speeds import LEASE_TIMEOUT_S

# The client's heartbeat may stop this long before all motion is stopped.
HEARTBEAT_TIMEOUT_S = 0.5
# The first heartbeat may take this long (the client is still starting).
FIRST_HEARTBEAT_S = 5.0


class Watchdogs:
    def __init__(self, watch_client: bool, heartbeat_timeout_s: float = HEARTBEAT_TIMEOUT_S
                 ) -> None:
        self.watch_client = watch_client
        self.heartbeat_timeout_s = heartbeat_timeout_s
        self.lease_until_s = -1.0
        self.heartbeat_until = time.monotonic() + FIRST_HEARTBEAT_S
        self.client_lost = False
        self._parent_pid = os.getppid()

    # ---- hold-to-run lease (worker time) --------------------------------------------
    def renew_lease(self, t_s: float, duration_s: float) -> None:
        """Renew for ``duration_s`` (at most the lease timeout); 0 ends it at once
        (the operator let go)."""
        if duration_s <= 0.0:
            self.drop_lease()
            return
        self.lease_until_s = t_s + min(LEASE_TIMEOUT_S, duration_s)

    def drop_lease(self) -> None:
        self.lease_until_s = -1.0

    def lease_alive(self, t_s: float) -> bool:
        return t_s <= self.lease_until_s

    # ---- client heartbeat and parent (real time) --------------------------------------
    def heartbeat(self) -> bool:
        """A heartbeat arrived; True when it ends a lost client."""
        self.heartbeat_until = time.monotonic() + self.heartbeat_timeout_s
        back = self.client_lost
        self.client_lost = False
        return back

    def client_newly_lost(self) -> bool:
        """True once, in the cycle the heartbeat ran out."""
        if not self.watch_client or self.client_lost:
            return False
        if time.monotonic() > self.heartbeat_until:
            self.client_lost = True
            return True
        return False

    def client_gone(self) -> bool:
        """The heartbeat is lost and the parent process is gone for good."""
        return self.watch_client and self.client_lost and os.getppid() != self._parent_pid
