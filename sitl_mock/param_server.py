"""The parameter protocol of the vehicle, and the settings that steer its behaviour.

A part of `MockVehicle` (a mixin over its state); the table itself is `sitl_mock.params`.
"""

from __future__ import annotations

from sitl_mock.transport import Peer
from uavmon.mavlink.wire import mavlink


class ParamServer:
    """PARAM_REQUEST_LIST / READ / SET, and what a new value changes."""

    def _on_param(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        table = self.params
        msg_id = msg.get_msgId()
        if msg_id == mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_LIST:
            for i in range(len(table.order)):
                self._send_param(peer, i)
            return
        raw = msg.param_id
        name = (raw.decode("ascii", "replace") if isinstance(raw, bytes) else str(raw)).rstrip("\x00")
        if msg_id == mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_READ:
            index = msg.param_index
            if index < 0:
                index = table.order.index(name) if name in table.params else -1
            if table.by_index(index) is not None:
                self._send_param(peer, index)
            return
        if name not in table.params:
            return  # real firmware ignores unknown names (the GCS times out)
        param = table.params[name]
        value = table.decode_set(param, msg.param_value)
        if value is not None:
            param.value = value
            self._apply_param(name)
        for link in self.links:  # the new value goes to every ground station
            for p in list(link.peers):
                self._send_param(p, table.index(name))

    def _send_param(self, peer: Peer, index: int) -> None:
        param = self.params.by_index(index)
        assert param is not None
        self.send(peer, mavlink.MAVLink_param_value_message(
            param.name.encode("ascii"), self.params.wire_value(param), param.type, len(self.params.order),
            index))

    def _apply_param(self, name: str) -> None:
        p = self.params
        if name in ("WPNAV_SPEED", "MPC_XY_CRUISE"):
            self.flight.perf.cruise = p[name] / (100.0 if name == "WPNAV_SPEED" else 1.0)
        elif name in ("WPNAV_SPEED_UP", "MPC_TKO_SPEED"):
            self.flight.perf.climb = p[name] / (100.0 if name == "WPNAV_SPEED_UP" else 1.0)
        elif name == "WPNAV_SPEED_DN":
            self.flight.perf.descent_fast = p[name] / 100.0
        elif name in ("LAND_SPEED", "MPC_LAND_SPEED"):
            self.flight.perf.descent = p[name] / (100.0 if name == "LAND_SPEED" else 1.0)
        elif name in ("FS_GCS_TIMEOUT", "COM_DL_LOSS_T", "FS_LONG_TIMEOUT"):
            self._failsafe_timer.duration_s = max(p[name], 0.1)
        self.flavour.apply_param(self.flight, name, p[name])

    def _rtl_params(self) -> tuple[float, float]:
        return self.flavour.rtl_params(self.params)
