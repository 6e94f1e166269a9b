"""The closed loop: the planner decides, the vehicle flies, the cluster heads hand over.

- `handover`: what the loop needs from a source of handovers (`HandoverSource`, `Handover`):
  the companion computer's radio on a real aircraft, `uavmon.fly.replay_heads` in simulation.
- `schedule`: the offline simulator's rounds made into times a vehicle can keep (the
  decision margin, the cruise speed).
- `path`: the vehicle's clock in flight seconds, and its reported positions.
- `items`: the mission items the loop flies with.
- `rolling`: the short mission kept ahead of the vehicle (ArduPilot appends, PX4 short lists).
- `loop`: one flight (`FlightLoop`), its `FlightRecord` and `LoopState`.
- `result`: flight records to `uavmon simulate`'s JSON object plus the flight's fields.

`uavmon.cli.fly` (`uavmon-fly`) wires them to a vehicle and to the simulated heads. Nothing
here imports `sitl_mock`; importing this package imports nothing heavy.
"""
