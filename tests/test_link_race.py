"""The link's two threads share the "heartbeats came back" mark: the reader clears it when a
time_boot_ms tells whether the vehicle rebooted, the heartbeat thread when none came in
time. A heartbeat thread that tested the mark and then read it again could find it cleared
in between and die (TypeError), and the vehicle would stop hearing its ground station.

The window is a few bytecodes wide, so the test plays the two sides in lock-step: a trace
function on the heartbeat thread lets the test make one move after every bytecode of the
heartbeat loop (mark the vehicle regained, as a returning heartbeat does, or announce it, as
the reader does when a time_boot_ms comes), chosen at random, over many rounds of the loop,
on a real link to the real mock. With the check-then-read, about one round in four dies.
"""

from __future__ import annotations

import random
import threading

import pytest

from sitl_mock import MockVehicle
from sitl_mock.lossy_proxy import LossyProxy
from uavmon.mavlink.deadline import wall_now
from uavmon.mavlink.link import Link

pytestmark = [pytest.mark.slow, pytest.mark.timeout(60)]
ROUNDS = 40  # heartbeat-thread rounds (0.1 s apart) to race through


class LockStep:
    """After each bytecode of the heartbeat loop, wait for the test's move (while racing)."""

    def __init__(self) -> None:
        self.racing = False
        self.your_move = threading.Semaphore(0)
        self.moved = threading.Semaphore(0)

    def trace(self, frame, event, arg):
        if frame.f_code.co_name != "_heartbeat_loop":
            return None
        frame.f_trace_opcodes = True

        def local(frame, event, arg):
            if event == "opcode" and self.racing:
                self.your_move.release()
                self.moved.acquire(timeout=1.0)
            return local

        return local


def test_the_heartbeat_thread_survives_regains_cleared_by_the_reader():
    step = LockStep()
    moves = random.Random(13)
    with MockVehicle(links=["udpin:127.0.0.1:0"], autopilot="ardupilot", speedup=10) as mock, \
            LossyProxy(("127.0.0.1", mock.port()), seed=0) as proxy:
        threading.settrace(step.trace)
        try:
            link = Link.open(f"udpout:127.0.0.1:{proxy.port}")
        finally:
            threading.settrace(None)
        with link:
            link.wait_vehicle(10)
            rounds = threading.Semaphore(0)
            link.add_periodic(rounds.release)
            announced: list[bool] = []
            link.on_regained(announced.append)
            marks = done = 0
            step.racing = True
            try:
                while done < ROUNDS and link._beater.is_alive():
                    if step.your_move.acquire(timeout=0.5):
                        if moves.random() < 0.5:
                            link._regained_at = wall_now()  # heartbeats came back after a loss
                            marks += 1
                        else:
                            link._announce_regained()  # the reader saw a time_boot_ms
                        step.moved.release()
                    done += rounds.acquire(blocking=False)
            finally:
                step.racing = False
                step.moved.release()
            assert link._beater.is_alive(), "the heartbeat thread died"
            assert done == ROUNDS
            assert 0 < len(announced) <= marks  # a regain is announced at most once
            # And its heartbeats still reach the vehicle (the only frames this link sends).
            sent = proxy.stats()["forward"]["received"]
            for _ in range(50):  # up to 5 s of heartbeat rounds
                if proxy.stats()["forward"]["received"] >= sent + 2:
                    break
                assert rounds.acquire(timeout=10)
            assert proxy.stats()["forward"]["received"] >= sent + 2
