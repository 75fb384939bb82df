"""Parameters of the ``sim`` node shared by its arm loop (:mod:`rc2_sim.nodes.sim_node`) and its mobile-base
loop (:mod:`rc2_sim.nodes.mobile_sim`): the top-level ``SimParams``, ``obstacle.<name>.*`` and the error
that ends a run which cannot go on.
"""

from __future__ import annotations

from dataclasses import dataclass

from rc2_core.params import param
from rc2_sim.physics import COMMAND_MODES, OBSTACLE_SHAPES, SAFE_BEHAVIOURS


@dataclass(frozen=True)
class SimParams:
    """Top-level parameters of the sim node.

    Groups with their own dataclass: ``velocity_pd.*``, ``disturbance.*``, ``fault.*``, ``camera.*``,
    ``obstacle.<name>.*`` (see :data:`PARAMETER_GROUPS`).
    """

    robot: str = param("planar_2r", "robot name in config/robots (or a .urdf path)")
    rate_hz: float = param(1000.0, "physics rate [Hz]; state k is stamped k / rate_hz", low=1.0, high=1e5)
    command_mode: str = param("", "'' = robot default | torque | velocity (ideal kinematic) | velocity_pd "
                              "(torque robot + inner PD velocity loop + gravity compensation, 001 Task 2)",
                              choices=("", *COMMAND_MODES))
    lockstep: bool = param(True, "wait for the command answering each state before stepping")
    lockstep_timeout_s: float = param(5.0, "wall time to wait for a lockstep command before the safe behaviour [s] "
                                      "(generous: a stall of a loaded machine must not change the experiment)",
                                      low=1e-3, high=3600.0, dynamic=True)
    expected_subscribers: int = param(1, "/joint_states subscribers to match before step 0", low=0, high=1000)
    expected_nodes: tuple[str, ...] = param((), "fully qualified names of the nodes whose joint_states subscription "
                                            "must be discovered and matched before step 0 (rc2 launch names the "
                                            "recorder, the controller and the detectors: a user's echo does not count)")
    startup_timeout_s: float = param(60.0, "wall time for the start-up (graph matched and the first state answered) "
                                     "before the node gives up with an error naming what is missing [s] (0 = wait "
                                     "forever)", low=0.0, high=86400.0)
    republish_period_s: float = param(0.1, "while a state is unanswered, publish it again with the same stamp this "
                                      "often [s, wall] (an answer lost in a discovery race is then asked for again)",
                                      low=1e-3, high=60.0, dynamic=True)
    clock_topic: str = param("/clock", "topic of the simulated clock (a second simulator in one graph uses a "
                             "relative 'clock', so that only one drives /clock)")
    exclusive: bool = param(True, "refuse to step while another node also publishes this simulator's joint_states "
                            "or clock topic (two runs sharing a ROS_DOMAIN_ID would drive each other's robots)")
    lockstep_peers: tuple[str, ...] = param((), "further lockstep participants: topics (sensor_msgs/JointState) on "
                                            "which an answer stamped with each state's stamp must also arrive "
                                            "before stepping, e.g. /collision/residual")
    real_time_factor: float = param(1.0, "free-running pace: sim s per wall s (0 = as fast as possible)",
                                    low=0.0, high=1e6, dynamic=True)
    safe_behaviour: str = param("hold", "on command timeout: hold | zero_torque | brake", choices=SAFE_BEHAVIOURS,
                                dynamic=True)
    command_timeout_s: float = param(0.5, "sim time without a valid command before the safe behaviour "
                                     "[s] (0 = never)", low=0.0, dynamic=True)
    hold_kp: float = param(200.0, "hold: tau = g(q) + kp (q_hold - q) - kd qd, kp [N m/rad]", low=0.0, dynamic=True)
    hold_kd: float = param(30.0, "hold: kd [N m s/rad]", low=0.0, dynamic=True)
    brake_damping: float = param(10.0, "brake: tau = -b qd, b [N m s/rad]", low=0.0, dynamic=True)
    initial_position: tuple[float, ...] = param((), "initial q [rad or m] (() = zeros)")
    initial_velocity: tuple[float, ...] = param((), "initial qd [rad/s or m/s] (() = zeros)")
    viscous_friction: tuple[float, ...] = param((), "viscous friction Fv per joint [N m s/rad] (() = robot YAML)",
                                                low=0.0)
    coulomb_friction: tuple[float, ...] = param((), "Coulomb friction Fc per joint [N m] (() = none)", low=0.0)
    gravity: tuple[float, ...] = param((0.0, 0.0, -9.81), "world gravity [m/s^2]")
    max_time_s: float = param(0.0, "stop stepping when sim time reaches this [s] (0 = unlimited)", low=0.0)
    at_max_time: str = param("exit", "then: exit (status 0) | idle (keep the node up, republish the final /clock "
                             "until shut down: how rc2 launch ends a run at exactly its duration)",
                             choices=("exit", "idle"))
    clock_every: int = param(0, "publish /clock every N steps (0 = about 100 Hz: round(rate_hz / 100))", low=0,
                             high=1_000_000)
    obstacles: tuple[str, ...] = param((), "names of static obstacles, each configured under obstacle.<name>.*")
    targets: tuple[str, ...] = param((), "names of visual targets for the camera (coloured discs on a plate), each "
                                     "configured under target.<name>.*")


@dataclass(frozen=True)
class ObstacleParams:
    """One static obstacle (``obstacle.<name>.*``)."""

    shape: str = param("box", "box | sphere | cylinder (axis along world z)", choices=OBSTACLE_SHAPES)
    position: tuple[float, ...] = param((0.0, 0.0, 0.0), "centre xyz in the world [m]")
    size: tuple[float, ...] = param((0.1, 0.1, 0.1), "box full sizes xyz [m]", low=0.0)
    radius: float = param(0.05, "sphere / cylinder radius [m]", low=0.0)
    length: float = param(0.1, "cylinder length [m]", low=0.0)


@dataclass(frozen=True)
class TargetParams:
    """One visual target (``target.<name>.*``): a plate with coloured discs (``rc2_sim.targets.PlanarTarget``).

    Disc i is the i-th colour of red, green, blue, yellow, magenta, cyan; its top face's centre is the
    point (x_i, y_i, 0) of the target frame, and the discs face the target frame's +z.
    """

    link: str = param("", "robot link carrying the target ('' = the world); position/rpy are then in that link")
    position: tuple[float, ...] = param((0.0, 0.0, 0.0), "target frame origin in the world (or the link) [m]")
    rpy: tuple[float, ...] = param((0.0, 0.0, 0.0), "target frame roll-pitch-yaw in the world (or the link) [rad]")
    points: tuple[float, ...] = param((0.05, 0.05, -0.05, 0.05, -0.05, -0.05, 0.05, -0.05),
                                      "disc centres (x, y) in the target frame, flat, 1 to 6 discs [m]")
    disc_radius: float = param(0.012, "disc radius [m]", low=1e-6)
    plate_size: tuple[float, ...] = param((0.2, 0.2), "plate full size (x, y) [m] (0 = no plate)", low=0.0)
    segment: tuple[int, ...] = param((), "indices (i, j) of two discs joined by a dark bar: the segment feature of "
                                     "003 P10.5 (() = none)", low=0)
    segment_width: float = param(0.004, "bar width [m]", low=1e-6)
    velocity: tuple[float, ...] = param((0.0, 0.0, 0.0), "world target: constant velocity of the origin [m/s]")
    angular_velocity: tuple[float, ...] = param((0.0, 0.0, 0.0), "world target: constant angular velocity, "
                                                "world axes [rad/s]")
    amplitude: tuple[float, ...] = param((0.0, 0.0, 0.0), "world target: sinusoidal displacement amplitude "
                                         "a sin(2 pi f t) [m]")
    frequency_hz: float = param(0.0, "world target: frequency f of the sinusoid [Hz]", low=0.0)


class GraphError(RuntimeError):
    """The run cannot go on: start-up not complete within ``startup_timeout_s``, or another simulator in the graph."""
