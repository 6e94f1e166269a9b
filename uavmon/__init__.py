"""uavmon: plan and fly UAV data collection over a wildlife sensor network.

The paper's model (value of information, a virtual grid of cluster heads, Q-learning path
planning) lives in `uavmon.model`, `uavmon.planners` and `uavmon.sim`; the MAVLink side in
`uavmon.mission`, `uavmon.mavlink` and `uavmon.fly`.
"""

__version__ = "0.1.0"
