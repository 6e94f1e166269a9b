"""`uavmon-fly --mock --mock-faults SPEC`: the mock's two links through a bad radio.

Both links of the mock vehicle (the ground station's and the cluster heads') are relayed by
`sitl_mock.lossy_proxy.LossyProxy`, one each, with the same faults in both directions
(ACKs, heartbeats and position reports included), seeded from the scenario's seed; without
faults the links are used directly. What each relay did is reported in the flight's JSON.

The bad radio is the mock's gear, not the product's: this module is the CLI's one door to it
(`tools/layers.py`), so `--mock-faults` is parsed here too.
"""

from __future__ import annotations

from typing import Any


def parse_mock_faults(text: str, option: str = "--mock-faults"):
    """The faults SPEC of the mock's radio (`sitl_mock.link_faults`); BadInput names a bad one."""
    from sitl_mock.link_faults import parse_faults

    return parse_faults(text, option)


class MockRadio:
    """Where the ground station and the heads connect to reach the mock (see the docstring)."""

    def __init__(self, mock, faults=None, seed: int = 0) -> None:
        self.faults = faults
        self._proxies: dict[str, Any] = {}
        self._final: dict[str, Any] = {}
        addresses = {"gcs": mock.gcs_address, "heads": mock.companion_address}
        self._connect = {name: mock.connect_string(address) for name, address in addresses.items()}
        if faults is None:
            return
        from sitl_mock.lossy_proxy import LossyProxy

        try:
            for stream, (name, address) in enumerate(addresses.items()):
                _, host, port = address.split(":")
                proxy = LossyProxy((host, int(port)), forward=faults, reverse=faults,
                                   seed=seed * 2 + stream).start()
                self._proxies[name] = proxy
                self._connect[name] = f"udpout:127.0.0.1:{proxy.port}"
        except BaseException:
            self.close()
            raise

    @property
    def gcs_connect(self) -> str:
        return self._connect["gcs"]

    @property
    def heads_connect(self) -> str:
        return self._connect["heads"]

    def describe(self) -> str:
        return "" if self.faults is None else f" through a lossy radio ({self.faults.describe()}, both ways)"

    def report(self) -> dict[str, Any] | None:
        """The faults and what each relay did (None without faults)."""
        if self.faults is None:
            return None
        live = {name: proxy.stats() for name, proxy in self._proxies.items()}
        return {"faults": self.faults.describe(), **(live or self._final)}

    def close(self) -> None:
        for name, proxy in self._proxies.items():
            proxy.stop()
            self._final[name] = proxy.stats()
        self._proxies.clear()
