"""Discovery settling of ``rc2 topic list | node list | topic info`` (issue 10, Tools under load:
"8, 8, 2, 2, 2 topics in five calls"), against a scripted graph whose endpoint discovery lags its
node discovery, as it does on a loaded machine. No ROS: the graph is a fake node."""

from __future__ import annotations

import time
from dataclasses import dataclass

from rc2_bringup.topic_cli import graph_complete, settle_graph

# the sim's endpoints arrive this long after its node name: longer than a fixed 1 s spin plus the
# old 0.3 s stability window, so a list taken after "no change for a while" alone is partial
ENDPOINT_LAG_S = 1.6
SPIN_TIME_S = 5.0  # the CLI default: the bound on any wait


@dataclass
class Info:
    node_name: str
    node_namespace: str


class LaggingGraph:
    """A node list that shows ``/sim`` at once, and its topics only ``lag_s`` later."""

    def __init__(self, lag_s: float) -> None:
        self.t0 = time.monotonic()
        self.lag_s = lag_s

    def _late(self) -> bool:
        return time.monotonic() - self.t0 >= self.lag_s

    def get_fully_qualified_name(self) -> str:
        return "/_rc2_topic"

    def get_node_names_and_namespaces(self) -> list[tuple[str, str]]:
        return [("_rc2_topic", "/"), ("sim", "/")]

    def _pubs(self) -> dict[str, list[str]]:
        own = {"/rosout": ["_rc2_topic"], "/parameter_events": ["_rc2_topic"]}
        if self._late():
            for t in ("/rosout", "/parameter_events"):
                own[t].append("sim")
            own.update({"/joint_states": ["sim"], "/clock": ["sim"]})
        return own

    def get_topic_names_and_types(self) -> list[tuple[str, list[str]]]:
        return [(t, ["x/msg/Y"]) for t in sorted(self._pubs())]

    def get_publishers_info_by_topic(self, topic: str) -> list[Info]:
        return [Info(n, "/") for n in self._pubs().get(topic, [])]

    def get_subscriptions_info_by_topic(self, topic: str) -> list[Info]:
        return []

    def get_publisher_names_and_types_by_node(self, name: str, ns: str) -> list[tuple[str, list[str]]]:
        return [(t, ["x/msg/Y"]) for t, nodes in self._pubs().items() if name in nodes]


def test_a_list_waits_for_the_endpoints_of_every_known_node() -> None:
    g = LaggingGraph(ENDPOINT_LAG_S)
    topics = settle_graph(g, lambda: [t for t, _ in g.get_topic_names_and_types()], SPIN_TIME_S,
                          spin=time.sleep)
    assert topics == ["/clock", "/joint_states", "/parameter_events", "/rosout"]
    assert time.monotonic() - g.t0 < SPIN_TIME_S  # ended on completeness, not at the bound


def test_without_the_completeness_check_the_answer_is_partial() -> None:
    """The failure seen under load, reproduced: stability alone ends the wait too early."""
    g = LaggingGraph(ENDPOINT_LAG_S)
    topics = settle_graph(g, lambda: [t for t, _ in g.get_topic_names_and_types()], SPIN_TIME_S,
                          stable_s=0.3, complete=lambda: True, spin=time.sleep)
    assert topics == ["/parameter_events", "/rosout"]


def test_graph_complete_flags_unknown_endpoint_owners() -> None:
    g = LaggingGraph(0.0)
    assert graph_complete(g)
    g.get_publishers_info_by_topic = lambda topic: [Info("_NODE_NAME_UNKNOWN_", "_NODE_NAMESPACE_UNKNOWN_")]  # type: ignore[method-assign]
    assert not graph_complete(g)


def test_a_graph_of_this_node_alone_is_not_complete() -> None:
    g = LaggingGraph(0.0)
    g.get_node_names_and_namespaces = lambda: [("_rc2_topic", "/")]  # type: ignore[method-assign]
    assert not graph_complete(g)


def test_a_never_complete_graph_is_bounded_by_the_spin_time() -> None:
    g = LaggingGraph(1e9)
    t0 = time.monotonic()
    settle_graph(g, lambda: g.get_topic_names_and_types(), 1.0, spin=time.sleep)
    # one spin step (50 ms) past the bound at most, plus scheduling slack on a loaded machine
    assert time.monotonic() - t0 < 1.0 + 0.5
