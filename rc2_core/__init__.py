"""rc2's base package, under every other one: robot registry, parameter schema, friction model, node plumbing.

It imports no other rc2 package. ``rc2_core.robots`` (where each robot's URDF and YAML live),
``rc2_core.params`` (parameter dataclass fields with descriptions and rules) and
``rc2_core.friction`` (the joint friction model shared by the simulator and the believed model)
are pure; ``rc2_core.rosutil`` is the node plumbing (stamps, QoS, parameters, diagnostics, main()).
"""
