"""The network fixture's rule: skip without root, but never skip in CI."""

from __future__ import annotations

import pytest

from tests.vcell import conftest


def test_without_root_the_network_tests_skip_saying_why(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(conftest.os, "geteuid", lambda: 1000)
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception, match="need root"):
        conftest.require_network()


def test_in_ci_a_missing_privilege_fails(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(conftest.os, "geteuid", lambda: 1000)
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match=r"CI=true.*need root"):
        conftest.require_network()
