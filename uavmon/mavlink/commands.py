"""MAVLink commands with acknowledgement: COMMAND_LONG / COMMAND_INT, ACK wait, retries.

The command protocol (https://mavlink.io/en/services/command.html): send, wait for the
COMMAND_ACK of that command addressed to us; with no ACK within the link's reply timeout
(wall time: latency; it follows the round trip measured on the link, `resend_timer`, at most
`timeout_s`, which is also the wait before any round trip was measured) resend, COMMAND_LONG
with its `confirmation` field incremented, at most `retries` times (more on a link measured
to lose packets). A call that names its own `timeout_s` waits exactly that long for each ACK.
IN_PROGRESS means the vehicle is working
on it: we stop resending and wait for the final ACK on vehicle time
(`in_progress_timeout_s`). Any result other than ACCEPTED raises
`CommandRejected(command, result)` with the vehicle's STATUSTEXT of the moment as the reason
(ArduPilot: "PreArm: ...", PX4: "Preflight Fail: ..."), so a user sees *why*.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from uavmon.mavlink.deadline import Deadline
from uavmon.mavlink.errors import CommandRejected, LinkTimeout
from uavmon.mavlink.link import Link
from uavmon.mavlink.link_quality import resend_budget
from uavmon.mavlink.resend_timer import Exchange
from uavmon.mavlink.telemetry import Telemetry
from uavmon.mavlink.wire import mavlink

REASON_GRACE_S = 0.25  # how long to wait for the STATUSTEXT that explains a refusal
ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
IN_PROGRESS = mavlink.MAV_RESULT_IN_PROGRESS


def command_name(command: int) -> str:
    entry = mavlink.enums["MAV_CMD"].get(command)
    return entry.name if entry is not None else f"MAV_CMD {command}"


def result_name(result: int) -> str:
    entry = mavlink.enums["MAV_RESULT"].get(result)
    return entry.name if entry is not None else f"MAV_RESULT {result}"


@dataclass(frozen=True)
class CommandSettings:
    """The ACK timeout (wall seconds) before the link's round trip is measured, and the most
    it may then be (`uavmon.mavlink.resend_timer`), and resends: `retries` on a clean link,
    up to `max_retries` on a lossy one (`uavmon.mavlink.link_quality`), unless a call names
    its own `retries`."""

    timeout_s: float = 1.0
    retries: int = 5
    in_progress_timeout_s: float = 30.0
    max_retries: int = 30
    step_failure: float = 1e-6


class Commands:
    """Send commands to the link's vehicle and wait for their ACK."""

    def __init__(self, link: Link, telemetry: Telemetry, settings: CommandSettings | None = None):
        self.link = link
        self.telemetry = telemetry
        self.settings = settings or CommandSettings()
        self.waits: list[float] = []  # the ACK timeouts of the last command, one per send

    def long(self, command: int, params: Sequence[float] = (), *, retries: int | None = None,
             timeout_s: float | None = None):
        """COMMAND_LONG with up to 7 params (missing ones 0); returns the COMMAND_ACK."""
        values = [float(p) for p in params] + [0.0] * (7 - len(params))
        if len(values) != 7:
            raise ValueError("COMMAND_LONG takes at most 7 parameters")
        sysid, compid = self._target()

        def build(attempt: int):
            return self.link.mav.command_long_encode(sysid, compid, command, min(attempt, 255),
                                                     *values)

        return self._run(command, build, retries, timeout_s)

    def int_(self, command: int, params: Sequence[float] = (), x: int = 0, y: int = 0,
             z: float = 0.0, frame: int = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, *,
             retries: int | None = None, timeout_s: float | None = None):
        """COMMAND_INT (positions as int 1e7 degrees); returns the COMMAND_ACK."""
        values = [float(p) for p in params] + [0.0] * (4 - len(params))
        sysid, compid = self._target()

        def build(_attempt: int):
            return self.link.mav.command_int_encode(sysid, compid, frame, command, 0, 0,
                                                    *values[:4], int(x), int(y), float(z))

        return self._run(command, build, retries, timeout_s)

    def _target(self) -> tuple[int, int]:
        v = self.link.vehicle
        if v is None:
            raise LinkTimeout("no vehicle connected")
        return v.sysid, v.compid

    def _wait_s(self, fixed_s: float | None) -> float:
        """This send's ACK timeout: the caller's own, or what the link needs now."""
        wait = fixed_s if fixed_s is not None else self.link.resend_timer.timeout(self.settings.timeout_s)
        self.waits.append(wait)
        return wait

    def _run(self, command: int, build, retries: int | None, timeout_s: float | None):
        settings = self.settings
        if retries is None:
            retries = resend_budget(settings.retries, max(settings.retries, settings.max_retries),
                                    self.link.downlink.loss(), settings.step_failure)
        link = self.link
        name = command_name(command)
        self.waits = []

        def ours(msg) -> bool:
            return link.from_vehicle(msg) and msg.command == command and link.addressed_to_us(msg)

        started = link.clock.now_s()
        exchange = Exchange(link.resend_timer)
        answered = False  # the first ACK of any kind times the round trip (once, Karn)
        with link.subscribe(("COMMAND_ACK",), ours) as sub:
            for attempt in range(retries + 1):
                exchange.sent()  # before the send: the clock starts before the datagram leaves
                link.send(build(attempt))
                deadline = Deadline(self._wait_s(timeout_s))
                while not deadline.expired():
                    ack = sub.get(deadline.wall_remaining())
                    if ack is None:
                        continue
                    if not answered:
                        answered = True
                        exchange.answered()
                    if ack.result == IN_PROGRESS:
                        deadline = Deadline(settings.in_progress_timeout_s, link.clock)
                        continue
                    if ack.result == ACCEPTED:
                        return ack
                    raise CommandRejected(name, result_name(ack.result),
                                          self.telemetry.reason_for_refusal(REASON_GRACE_S))
                if not answered:
                    link.resend_timer.back_off()
        said = self.telemetry.reason_since(started)
        raise LinkTimeout(f"no COMMAND_ACK for {name} after {retries + 1} sends "
                          f"({_waits_text(self.waits)})" + (f"; the vehicle said: {said}" if said else ""))


def _waits_text(waits: Sequence[float]) -> str:
    """'0.5 s apart', or '0.02 to 0.32 s apart' when the waits backed off."""
    low, high = min(waits), max(waits)
    return f"{low:.3g} s apart" if high - low < 1e-9 else f"{low:.2g} to {high:.2g} s apart"
