"""``rc2 sim``: the simulator node for interactive use (free-running unless ``--lockstep``)."""

from __future__ import annotations

from rc2_sim.nodes import sim_node


def main(argv: list[str]) -> int:
    return sim_node.main(argv, interactive=True)
