"""
psdtrace C++ core
"""
from __future__ import annotations
import collections.abc
import numpy
import numpy.typing
import typing
__all__: list[str] = ['AmbientFlickerShape', 'Arm', 'ArmFitOptions', 'ArmFitReport', 'ArmType', 'Backlash', 'BacklashCompensator', 'BacklashOptions', 'ClosedLoop', 'ClosedLoopOptions', 'ContactModel', 'ContactOptions', 'ContactPoint', 'ContactResult', 'Contour', 'ContourMetrics', 'ContourMetricsOptions', 'ContourQuery', 'ControlStop', 'Controller', 'ControllerOptions', 'ControllerRecord', 'CubicMap', 'CubicMapFitter', 'CubicNormalization', 'DeviationInterval', 'DeviceSim', 'DeviceSimOptions', 'DeviceSimReport', 'Drive', 'DriveOptions', 'EncoderSide', 'FitLoss', 'FitOptions', 'FitReport', 'FollowerCommand', 'FollowerInput', 'FollowerOptions', 'FollowerState', 'FollowerStop', 'ForceAxes', 'ForceCalibration', 'ForceFollower', 'ForceSensor', 'ForceSensorOptions', 'Fusion', 'FusionOptions', 'FusionResult', 'FusionSource', 'JointBacklashEstimate', 'JointOptions', 'MaterialSide', 'OnlineEstimate', 'OnlineEstimator', 'OnlineEstimatorOptions', 'OnlineStatus', 'OnlineTrack', 'OnlineUpdate', 'PSD_LOW_INTENSITY', 'PSD_NO_POSITION', 'PSD_SATURATED', 'PanTiltArm', 'PanTiltArmOptions', 'Planar2RArm', 'Planar2RArmOptions', 'Plant', 'PlantOptions', 'PolylineIndex', 'PositionReference', 'ProbeReach', 'ProbeReachOptions', 'PrunedTerm', 'PsdCamera', 'PsdCameraOptions', 'PsdChain', 'PsdChainOptions', 'PsdFormula', 'PsdNoiseEstimate', 'PsdNoiseModel', 'PsdReference', 'PsdSpot', 'PsdWindow', 'RecoveryOptions', 'RunOptions', 'SerialOptions', 'SetAsidePoint', 'SinusoidContourOptions', 'SoftLimits', 'Step90ContourOptions', 'StopReason', 'TargetDeviation', 'TargetDeviationOptions', 'TranslationFit', 'TruthComparison', 'UnreachableStretch', 'align_to_ticks', 'arc_length', 'backlash_path_cost', 'contact_path', 'contour_metrics', 'covered_span', 'cubic_term_count', 'cubic_term_names', 'cubic_term_powers', 'cut_to_span', 'deviation_along_target', 'deviation_intervals', 'discrete_frechet_distance', 'encoder_counts_to_joint_angle', 'encoder_quantum', 'encoder_tool_centres', 'find_corners', 'first_arm_joint', 'fit_arm_calibration', 'fit_translation', 'follower_is_following', 'follower_is_terminal', 'force_lsb', 'frechet_distance', 'hausdorff_distance', 'joint_count', 'joint_names', 'joint_positions', 'joint_rates_from_velocity', 'joint_torques_from_tip_force', 'joint_torques_from_tool_centre_force', 'led_position', 'max_joints', 'measure_dark_offsets', 'modulation_cycles', 'nominal_controller_options', 'online_estimator_options', 'probe_reachable', 'psd_tool_centres', 'recover_encoder_path', 'recover_psd_path', 'resample_by_count', 'resample_by_spacing', 'run_online_estimator', 'slot_led', 'slot_time', 'smooth_random_walk', 'square_wave', 'tool_centre_from_led', 'tool_point_position', 'validate_controller_options', 'validate_online_estimator_options', 'validate_recovery_options', 'wire_joint_rates']
class PsdFormula:
    """
    Members:
    
      duo_lateral
    
      tetra_lateral
    
      pin_cushion
    """
    __members__: typing.ClassVar[dict[str, PsdFormula]]
    duo_lateral: typing.ClassVar[PsdFormula]
    pin_cushion: typing.ClassVar[PsdFormula]
    tetra_lateral: typing.ClassVar[PsdFormula]
    @typing.overload
    def __eq__(self, other: PsdFormula) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: PsdFormula) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class PsdReference:
    """
    Members:
    
      square
    
      sine
    """
    __members__: typing.ClassVar[dict[str, PsdReference]]
    sine: typing.ClassVar[PsdReference]
    square: typing.ClassVar[PsdReference]
    @typing.overload
    def __eq__(self, other: PsdReference) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: PsdReference) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class PsdWindow:
    """
    Members:
    
      boxcar
    
      hann
    """
    __members__: typing.ClassVar[dict[str, PsdWindow]]
    boxcar: typing.ClassVar[PsdWindow]
    hann: typing.ClassVar[PsdWindow]
    @typing.overload
    def __eq__(self, other: PsdWindow) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: PsdWindow) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class PsdChainOptions:
    formula: PsdFormula
    reference: PsdReference
    window: PsdWindow
    def __init__(self) -> None:
        ...
    @property
    def active_length_u(self) -> float:
        ...
    @active_length_u.setter
    def active_length_u(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def active_length_v(self) -> float:
        ...
    @active_length_v.setter
    def active_length_v(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def adc_full_scale(self) -> float:
        ...
    @adc_full_scale.setter
    def adc_full_scale(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def channel_gain(self) -> typing.Annotated[list[float], "FixedSize(4)"]:
        ...
    @channel_gain.setter
    def channel_gain(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(4)"]) -> None:
        ...
    @property
    def dark_offset(self) -> typing.Annotated[list[float], "FixedSize(4)"]:
        ...
    @dark_offset.setter
    def dark_offset(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(4)"]) -> None:
        ...
    @property
    def led_count(self) -> int:
        ...
    @led_count.setter
    def led_count(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def min_intensity(self) -> float:
        ...
    @min_intensity.setter
    def min_intensity(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def modulation_frequency(self) -> float:
        ...
    @modulation_frequency.setter
    def modulation_frequency(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def reference_phase(self) -> float:
        ...
    @reference_phase.setter
    def reference_phase(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def sample_rate(self) -> float:
        ...
    @sample_rate.setter
    def sample_rate(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def samples_per_slot(self) -> int:
        ...
    @samples_per_slot.setter
    def samples_per_slot(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def settle_samples(self) -> int:
        ...
    @settle_samples.setter
    def settle_samples(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def start_time(self) -> float:
        ...
    @start_time.setter
    def start_time(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class PsdChain:
    def __init__(self, options: PsdChainOptions) -> None:
        ...
    def max_outputs(self, frames: typing.SupportsInt | typing.SupportsIndex) -> int:
        ...
    @typing.overload
    def process(self, raw: numpy.typing.NDArray[numpy.int16]) -> dict:
        ...
    @typing.overload
    def process(self, raw: numpy.typing.NDArray[numpy.float32]) -> dict:
        ...
    @typing.overload
    def process(self, raw: numpy.typing.NDArray[numpy.float64]) -> dict:
        ...
    @typing.overload
    def process(self, raw: typing.Any) -> dict:
        ...
    def reset(self) -> None:
        ...
    @property
    def options(self) -> PsdChainOptions:
        ...
    @property
    def samples_seen(self) -> int:
        ...
class BacklashOptions:
    """
    Paper eq. 1: slope m, deadbands d+ >= d-.
    """
    def __init__(self) -> None:
        ...
    @property
    def deadband_minus(self) -> float:
        ...
    @deadband_minus.setter
    def deadband_minus(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def deadband_plus(self) -> float:
        ...
    @deadband_plus.setter
    def deadband_plus(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def initial_output(self) -> float:
        ...
    @initial_output.setter
    def initial_output(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def slope(self) -> float:
        ...
    @slope.setter
    def slope(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class Backlash:
    """
    Gear backlash (paper eq. 1) as a play operator.
    """
    def __init__(self, options: BacklashOptions) -> None:
        ...
    def apply(self, inputs: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> numpy.typing.NDArray[numpy.float64]:
        """
        Outputs for a 1-D array of inputs; the state carries over.
        """
    def reset(self, initial_output: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> None:
        ...
    def step(self, input: typing.SupportsFloat | typing.SupportsIndex) -> float:
        """
        One sample: the new output.
        """
    @property
    def options(self) -> BacklashOptions:
        ...
    @property
    def output(self) -> float:
        ...
class BacklashCompensator:
    """
    Inverse of a Backlash: the input that makes it follow a target.
    """
    def __init__(self, options: BacklashOptions) -> None:
        ...
    def apply(self, targets: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> numpy.typing.NDArray[numpy.float64]:
        """
        Input commands for a 1-D array of wanted outputs.
        """
    def reset(self, initial_output: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> None:
        ...
    def step(self, target_output: typing.SupportsFloat | typing.SupportsIndex) -> float:
        ...
    @property
    def command(self) -> float:
        ...
    @property
    def options(self) -> BacklashOptions:
        ...
    @property
    def output(self) -> float:
        ...
class Arm:
    """
    A planar arm: joints (q0, q1) <-> tool centre (y, z).
    """
    def forward(self, joints: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> typing.Any:
        """
        Joints (2,) or (N, 2) [rad] -> tool centre (y, z) [m].
        """
    def inverse(self, tool_centre: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> typing.Any:
        """
        Tool centre (2,) or (N, 2) [m] -> joints; ValueError if unreachable.
        """
    def jacobian(self, joints: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> typing.Any:
        """
        d(y, z)/d(q0, q1): (2, 2), or (N, 2, 2) for (N, 2) joints.
        """
    def sensor_axes(self, joints: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 2]"]:
        """
        Columns: the force sensor axes projected on the YZ plane.
        """
    def tool_angle(self, joints: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> typing.Any:
        """
        Rotation of the tool frame in the YZ plane [rad].
        """
    def tool_axis(self, joints: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        Unit (x, y, z) direction of the end effector axis.
        """
    def within_limits(self, joints: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> bool:
        ...
class PanTiltArmOptions:
    def __init__(self) -> None:
        ...
    @property
    def linear_axis_max(self) -> float:
        ...
    @linear_axis_max.setter
    def linear_axis_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def linear_axis_min(self) -> float:
        ...
    @linear_axis_min.setter
    def linear_axis_min(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def link_length(self) -> float:
        ...
    @link_length.setter
    def link_length(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def pan_max(self) -> float:
        ...
    @pan_max.setter
    def pan_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def pan_min(self) -> float:
        ...
    @pan_min.setter
    def pan_min(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def pivot_height(self) -> float:
        ...
    @pivot_height.setter
    def pivot_height(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def plane_x(self) -> float:
        ...
    @plane_x.setter
    def plane_x(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tilt_max(self) -> float:
        ...
    @tilt_max.setter
    def tilt_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tilt_min(self) -> float:
        ...
    @tilt_min.setter
    def tilt_min(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class PanTiltArm(Arm):
    """
    The paper's modified SCARA: linear x, pan, tilt.
    """
    def __init__(self, options: PanTiltArmOptions) -> None:
        ...
    def linear_axis(self, joints: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> float:
        """
        Linear x axis position [m] keeping the tool centre at x = plane_x.
        """
    @property
    def options(self) -> PanTiltArmOptions:
        ...
class Planar2RArmOptions:
    elbow_positive: bool
    def __init__(self) -> None:
        ...
    @property
    def base_y(self) -> float:
        ...
    @base_y.setter
    def base_y(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def base_z(self) -> float:
        ...
    @base_z.setter
    def base_z(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def elbow_max(self) -> float:
        ...
    @elbow_max.setter
    def elbow_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def elbow_min(self) -> float:
        ...
    @elbow_min.setter
    def elbow_min(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def lower_length(self) -> float:
        ...
    @lower_length.setter
    def lower_length(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def shoulder_max(self) -> float:
        ...
    @shoulder_max.setter
    def shoulder_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def shoulder_min(self) -> float:
        ...
    @shoulder_min.setter
    def shoulder_min(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def upper_length(self) -> float:
        ...
    @upper_length.setter
    def upper_length(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class Planar2RArm(Arm):
    """
    A two-link arm in the YZ plane.
    """
    def __init__(self, options: Planar2RArmOptions) -> None:
        ...
    @property
    def options(self) -> Planar2RArmOptions:
        ...
class DriveOptions:
    dynamic_gap: bool
    def __init__(self) -> None:
        ...
    @property
    def deadband_minus(self) -> float:
        ...
    @deadband_minus.setter
    def deadband_minus(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def deadband_plus(self) -> float:
        ...
    @deadband_plus.setter
    def deadband_plus(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def encoder_counts_per_revolution(self) -> int:
        ...
    @encoder_counts_per_revolution.setter
    def encoder_counts_per_revolution(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def gear_ratio(self) -> float:
        ...
    @gear_ratio.setter
    def gear_ratio(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def initial_gap_position(self) -> float:
        ...
    @initial_gap_position.setter
    def initial_gap_position(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def initial_joint_angle(self) -> float:
        ...
    @initial_joint_angle.setter
    def initial_joint_angle(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def initial_motor_speed(self) -> float:
        ...
    @initial_motor_speed.setter
    def initial_motor_speed(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def joint_coulomb_friction(self) -> float:
        ...
    @joint_coulomb_friction.setter
    def joint_coulomb_friction(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def joint_inertia(self) -> float:
        ...
    @joint_inertia.setter
    def joint_inertia(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def joint_viscous_friction(self) -> float:
        ...
    @joint_viscous_friction.setter
    def joint_viscous_friction(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_motor_acceleration(self) -> float:
        ...
    @max_motor_acceleration.setter
    def max_motor_acceleration(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_motor_speed(self) -> float:
        ...
    @max_motor_speed.setter
    def max_motor_speed(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def velocity_time_constant(self) -> float:
        ...
    @velocity_time_constant.setter
    def velocity_time_constant(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class Drive:
    """
    Velocity-controlled motor -> gearbox with backlash -> joint; encoder on the motor.
    """
    def __init__(self, options: DriveOptions) -> None:
        ...
    def run(self, joint_rate_commands: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], dt: typing.SupportsFloat | typing.SupportsIndex, external_torques: typing.Any = None) -> dict:
        """
        Steps once per command; returns dict of per-step joint_angle, motor_angle, encoder_counts.
        """
    def step(self, joint_rate_command: typing.SupportsFloat | typing.SupportsIndex, dt: typing.SupportsFloat | typing.SupportsIndex, external_torque: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> None:
        ...
    @property
    def encoder_counts(self) -> int:
        ...
    @property
    def encoder_joint_angle(self) -> float:
        ...
    @property
    def gap_position(self) -> float:
        ...
    @property
    def joint_angle(self) -> float:
        ...
    @property
    def joint_rate(self) -> float:
        ...
    @property
    def motor_angle(self) -> float:
        ...
    @property
    def motor_speed(self) -> float:
        ...
    @property
    def options(self) -> DriveOptions:
        ...
class FollowerState:
    """
    Members:
    
      zeroing
    
      approach
    
      follow
    
      uphill
    
      downhill
    
      wall_rising
    
      edge_falling
    
      done
    
      stopped_force_limit
    
      stopped_contact_lost
    
      stopped_approach_timeout
    
      stopped_invalid_input
    """
    __members__: typing.ClassVar[dict[str, FollowerState]]
    approach: typing.ClassVar[FollowerState]
    done: typing.ClassVar[FollowerState]
    downhill: typing.ClassVar[FollowerState]
    edge_falling: typing.ClassVar[FollowerState]
    follow: typing.ClassVar[FollowerState]
    stopped_approach_timeout: typing.ClassVar[FollowerState]
    stopped_contact_lost: typing.ClassVar[FollowerState]
    stopped_force_limit: typing.ClassVar[FollowerState]
    stopped_invalid_input: typing.ClassVar[FollowerState]
    uphill: typing.ClassVar[FollowerState]
    wall_rising: typing.ClassVar[FollowerState]
    zeroing: typing.ClassVar[FollowerState]
    @typing.overload
    def __eq__(self, other: FollowerState) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: FollowerState) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class FollowerStop:
    """
    Why the follower stopped.
    
    Members:
    
      none
    
      end_of_travel
    
      force_limit
    
      contact_lost
    
      approach_timeout
    
      invalid_input
    """
    __members__: typing.ClassVar[dict[str, FollowerStop]]
    approach_timeout: typing.ClassVar[FollowerStop]
    contact_lost: typing.ClassVar[FollowerStop]
    end_of_travel: typing.ClassVar[FollowerStop]
    force_limit: typing.ClassVar[FollowerStop]
    invalid_input: typing.ClassVar[FollowerStop]
    none: typing.ClassVar[FollowerStop]
    @typing.overload
    def __eq__(self, other: FollowerStop) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: FollowerStop) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class FollowerOptions:
    def __init__(self) -> None:
        ...
    @property
    def approach_speed(self) -> float:
        ...
    @approach_speed.setter
    def approach_speed(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def approach_timeout(self) -> float:
        ...
    @approach_timeout.setter
    def approach_timeout(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def contact_hysteresis(self) -> float:
        ...
    @contact_hysteresis.setter
    def contact_hysteresis(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def contact_lost_timeout(self) -> float:
        ...
    @contact_lost_timeout.setter
    def contact_lost_timeout(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def contact_threshold(self) -> float:
        ...
    @contact_threshold.setter
    def contact_threshold(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def control_period(self) -> float:
        ...
    @control_period.setter
    def control_period(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def downhill_hysteresis(self) -> float:
        ...
    @downhill_hysteresis.setter
    def downhill_hysteresis(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def downhill_threshold(self) -> float:
        ...
    @downhill_threshold.setter
    def downhill_threshold(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def edge_descent_depth(self) -> float:
        ...
    @edge_descent_depth.setter
    def edge_descent_depth(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def edge_descent_timeout(self) -> float:
        ...
    @edge_descent_timeout.setter
    def edge_descent_timeout(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def edge_force_threshold(self) -> float:
        ...
    @edge_force_threshold.setter
    def edge_force_threshold(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def edge_hysteresis(self) -> float:
        ...
    @edge_hysteresis.setter
    def edge_hysteresis(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def end_y(self) -> float:
        ...
    @end_y.setter
    def end_y(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def force_limit(self) -> float:
        ...
    @force_limit.setter
    def force_limit(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def force_setpoint(self) -> float:
        ...
    @force_setpoint.setter
    def force_setpoint(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gain_downhill_advance(self) -> float:
        ...
    @gain_downhill_advance.setter
    def gain_downhill_advance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gain_normal(self) -> float:
        ...
    @gain_normal.setter
    def gain_normal(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gain_uphill_brake(self) -> float:
        ...
    @gain_uphill_brake.setter
    def gain_uphill_brake(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gain_uphill_lift(self) -> float:
        ...
    @gain_uphill_lift.setter
    def gain_uphill_lift(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_velocity_y(self) -> float:
        ...
    @max_velocity_y.setter
    def max_velocity_y(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_velocity_z(self) -> float:
        ...
    @max_velocity_z.setter
    def max_velocity_z(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def min_state_time(self) -> float:
        ...
    @min_state_time.setter
    def min_state_time(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rate_filter_time_constant(self) -> float:
        ...
    @rate_filter_time_constant.setter
    def rate_filter_time_constant(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def state_filter_time_constant(self) -> float:
        ...
    @state_filter_time_constant.setter
    def state_filter_time_constant(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def travel_direction(self) -> int:
        ...
    @travel_direction.setter
    def travel_direction(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def travel_speed(self) -> float:
        ...
    @travel_speed.setter
    def travel_speed(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def uphill_hysteresis(self) -> float:
        ...
    @uphill_hysteresis.setter
    def uphill_hysteresis(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def uphill_threshold(self) -> float:
        ...
    @uphill_threshold.setter
    def uphill_threshold(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def wall_force_threshold(self) -> float:
        ...
    @wall_force_threshold.setter
    def wall_force_threshold(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def wall_hysteresis(self) -> float:
        ...
    @wall_hysteresis.setter
    def wall_hysteresis(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def wall_rate_threshold(self) -> float:
        ...
    @wall_rate_threshold.setter
    def wall_rate_threshold(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def wall_retreat_speed(self) -> float:
        ...
    @wall_retreat_speed.setter
    def wall_retreat_speed(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def zeroing_duration(self) -> float:
        ...
    @zeroing_duration.setter
    def zeroing_duration(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class FollowerInput:
    @typing.overload
    def __init__(self) -> None:
        ...
    @typing.overload
    def __init__(self, time: typing.SupportsFloat | typing.SupportsIndex, force_y: typing.SupportsFloat | typing.SupportsIndex, force_z: typing.SupportsFloat | typing.SupportsIndex, tool_centre_y: typing.SupportsFloat | typing.SupportsIndex, tool_centre_z: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def force_y(self) -> float:
        ...
    @force_y.setter
    def force_y(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def force_z(self) -> float:
        ...
    @force_z.setter
    def force_z(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def time(self) -> float:
        ...
    @time.setter
    def time(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tip_y(self) -> float:
        ...
    @tip_y.setter
    def tip_y(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tip_z(self) -> float:
        ...
    @tip_z.setter
    def tip_z(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tool_centre_y(self) -> float:
        ...
    @tool_centre_y.setter
    def tool_centre_y(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tool_centre_z(self) -> float:
        ...
    @tool_centre_z.setter
    def tool_centre_z(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class FollowerCommand:
    def __init__(self) -> None:
        ...
    @property
    def force_back(self) -> float:
        ...
    @property
    def force_back_rate(self) -> float:
        ...
    @property
    def force_back_smoothed(self) -> float:
        ...
    @property
    def force_y(self) -> float:
        ...
    @property
    def force_z(self) -> float:
        ...
    @property
    def force_z_smoothed(self) -> float:
        ...
    @property
    def in_contact(self) -> bool:
        ...
    @property
    def state(self) -> FollowerState:
        ...
    @property
    def velocity_y(self) -> float:
        ...
    @property
    def velocity_z(self) -> float:
        ...
class ForceFollower:
    def __init__(self, options: FollowerOptions) -> None:
        ...
    def reset(self) -> None:
        ...
    @typing.overload
    def step(self, input: FollowerInput) -> FollowerCommand:
        ...
    @typing.overload
    def step(self, time: typing.SupportsFloat | typing.SupportsIndex, force_y: typing.SupportsFloat | typing.SupportsIndex, force_z: typing.SupportsFloat | typing.SupportsIndex, tool_centre_y: typing.SupportsFloat | typing.SupportsIndex, tool_centre_z: typing.SupportsFloat | typing.SupportsIndex) -> FollowerCommand:
        ...
    @property
    def last_time(self) -> float:
        ...
    @property
    def options(self) -> FollowerOptions:
        ...
    @property
    def state(self) -> FollowerState:
        ...
    @property
    def stop_message(self) -> str:
        ...
    @property
    def stop_reason(self) -> FollowerStop:
        ...
    @property
    def tare_offset_y(self) -> float:
        ...
    @property
    def tare_offset_z(self) -> float:
        ...
    @property
    def ticks(self) -> int:
        ...
    @property
    def time_in_state(self) -> float:
        ...
class SinusoidContourOptions:
    def __init__(self) -> None:
        ...
    @property
    def amplitude(self) -> float:
        ...
    @amplitude.setter
    def amplitude(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def period(self) -> float:
        ...
    @period.setter
    def period(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def segments(self) -> int:
        ...
    @segments.setter
    def segments(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def y_max(self) -> float:
        ...
    @y_max.setter
    def y_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def y_min(self) -> float:
        ...
    @y_min.setter
    def y_min(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class Step90ContourOptions:
    def __init__(self) -> None:
        ...
    @property
    def block_centre(self) -> float:
        ...
    @block_centre.setter
    def block_centre(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def block_width(self) -> float:
        ...
    @block_width.setter
    def block_width(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def height(self) -> float:
        ...
    @height.setter
    def height(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def y_max(self) -> float:
        ...
    @y_max.setter
    def y_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def y_min(self) -> float:
        ...
    @y_min.setter
    def y_min(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class ContourQuery:
    @property
    def arc_length(self) -> float:
        ...
    @property
    def at_vertex(self) -> bool:
        ...
    @property
    def closest_point(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def normal(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def segment(self) -> int:
        ...
    @property
    def signed_distance(self) -> float:
        ...
    @property
    def tangent(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
class Contour:
    @staticmethod
    def sinusoid(options: SinusoidContourOptions = ...) -> Contour:
        ...
    @staticmethod
    def step90(options: Step90ContourOptions = ...) -> Contour:
        ...
    def __init__(self, points: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"]) -> None:
        ...
    def closest(self, point: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"]) -> ContourQuery:
        ...
    def closest_within(self, point: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], max_distance: typing.SupportsFloat | typing.SupportsIndex) -> ContourQuery | None:
        ...
    def point_at(self, arc_length: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    def query(self, points: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"]) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]]:
        """
        (closest_points, normals, tangents, signed_distances, arc_lengths) for points (N, 2).
        """
    def touching(self, point: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], radius: typing.SupportsFloat | typing.SupportsIndex) -> list[ContourQuery]:
        ...
    @property
    def direction(self) -> int:
        ...
    @property
    def length(self) -> float:
        ...
    @property
    def points(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        ...
    @property
    def segment_count(self) -> int:
        ...
class ContactOptions:
    def __init__(self) -> None:
        ...
    @property
    def damping(self) -> float:
        ...
    @damping.setter
    def damping(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def friction_coefficient(self) -> float:
        ...
    @friction_coefficient.setter
    def friction_coefficient(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def friction_smoothing_velocity(self) -> float:
        ...
    @friction_smoothing_velocity.setter
    def friction_smoothing_velocity(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def stiffness(self) -> float:
        ...
    @stiffness.setter
    def stiffness(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tool_radius(self) -> float:
        ...
    @tool_radius.setter
    def tool_radius(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class ContactPoint:
    @property
    def arc_length(self) -> float:
        ...
    @property
    def at_vertex(self) -> bool:
        ...
    @property
    def friction_force(self) -> float:
        ...
    @property
    def normal(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def normal_force(self) -> float:
        ...
    @property
    def penetration(self) -> float:
        ...
    @property
    def penetration_rate(self) -> float:
        ...
    @property
    def point(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def tangent(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
class ContactResult:
    @property
    def contact_count(self) -> int:
        ...
    @property
    def contacts(self) -> list[ContactPoint]:
        ...
    @property
    def force(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def in_contact(self) -> bool:
        ...
class ContactModel:
    def __init__(self, contour: Contour, options: ContactOptions = ...) -> None:
        ...
    def evaluate(self, centre: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], velocity: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"]) -> ContactResult:
        ...
    def evaluate_batch(self, centres: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], velocities: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"]) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]]:
        """
        (forces (N, 2), deepest penetrations (N)) for tool centres and velocities (N, 2).
        """
    @property
    def contour(self) -> Contour:
        ...
    @property
    def options(self) -> ContactOptions:
        ...
class ForceSensorOptions:
    def __init__(self) -> None:
        ...
    @property
    def adc_bits(self) -> int:
        ...
    @adc_bits.setter
    def adc_bits(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def bandwidth(self) -> float:
        ...
    @bandwidth.setter
    def bandwidth(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def bias(self) -> typing.Annotated[list[float], "FixedSize(2)"]:
        ...
    @bias.setter
    def bias(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(2)"]) -> None:
        ...
    @property
    def full_scale(self) -> float:
        ...
    @full_scale.setter
    def full_scale(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def noise_std(self) -> float:
        ...
    @noise_std.setter
    def noise_std(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def seed(self) -> int:
        ...
    @seed.setter
    def seed(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class ForceSensor:
    @staticmethod
    def robot_to_sensor(force: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], tool_angle: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @staticmethod
    def sensor_to_robot(force: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], tool_angle: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    def __init__(self, options: ForceSensorOptions = ...) -> None:
        ...
    def counts_to_force(self, counts: typing.Annotated[collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], "FixedSize(2)"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    def measure(self, force: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], tool_angle: typing.SupportsFloat | typing.SupportsIndex, dt: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[list[int], "FixedSize(2)"]:
        ...
    def measure_batch(self, forces: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], tool_angles: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], dt: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.int32], "[m, 2]"]:
        ...
    def measure_with_axes(self, force: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], axis_u: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], axis_v: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], dt: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[list[int], "FixedSize(2)"]:
        ...
    def reset(self, filtered: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"] = ...) -> None:
        ...
    @property
    def filtered(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def lsb(self) -> float:
        ...
    @property
    def options(self) -> ForceSensorOptions:
        ...
class AmbientFlickerShape:
    """
    Members:
    
      sine
    
      rectified
    """
    __members__: typing.ClassVar[dict[str, AmbientFlickerShape]]
    rectified: typing.ClassVar[AmbientFlickerShape]
    sine: typing.ClassVar[AmbientFlickerShape]
    @typing.overload
    def __eq__(self, other: AmbientFlickerShape) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: AmbientFlickerShape) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class PsdCameraOptions:
    ambient_flicker_shape: AmbientFlickerShape
    formula: PsdFormula
    shot_noise: bool
    @staticmethod
    def preset(name: str) -> PsdCameraOptions:
        ...
    def __init__(self) -> None:
        ...
    @property
    def active_length_u(self) -> float:
        ...
    @active_length_u.setter
    def active_length_u(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def active_length_v(self) -> float:
        ...
    @active_length_v.setter
    def active_length_v(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def adc_bits(self) -> int:
        ...
    @adc_bits.setter
    def adc_bits(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def adc_full_scale(self) -> float:
        ...
    @adc_full_scale.setter
    def adc_full_scale(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ambient_centroid_u(self) -> float:
        ...
    @ambient_centroid_u.setter
    def ambient_centroid_u(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ambient_centroid_v(self) -> float:
        ...
    @ambient_centroid_v.setter
    def ambient_centroid_v(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ambient_current(self) -> float:
        ...
    @ambient_current.setter
    def ambient_current(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ambient_flicker_depth(self) -> float:
        ...
    @ambient_flicker_depth.setter
    def ambient_flicker_depth(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ambient_flicker_frequency(self) -> float:
        ...
    @ambient_flicker_frequency.setter
    def ambient_flicker_frequency(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ambient_flicker_phase(self) -> float:
        ...
    @ambient_flicker_phase.setter
    def ambient_flicker_phase(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def aperture_diameter(self) -> float:
        ...
    @aperture_diameter.setter
    def aperture_diameter(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def camera_distance(self) -> float:
        ...
    @camera_distance.setter
    def camera_distance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def current_noise_density(self) -> float:
        ...
    @current_noise_density.setter
    def current_noise_density(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def dark_current(self) -> float:
        ...
    @dark_current.setter
    def dark_current(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def distortion_k1(self) -> float:
        ...
    @distortion_k1.setter
    def distortion_k1(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def distortion_k2(self) -> float:
        ...
    @distortion_k2.setter
    def distortion_k2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def focal_length(self) -> float:
        ...
    @focal_length.setter
    def focal_length(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def lambertian_order(self) -> float:
        ...
    @lambertian_order.setter
    def lambertian_order(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def led_count(self) -> int:
        ...
    @led_count.setter
    def led_count(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def led_radiant_intensity(self) -> float:
        ...
    @led_radiant_intensity.setter
    def led_radiant_intensity(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def modulation_frequency(self) -> float:
        ...
    @modulation_frequency.setter
    def modulation_frequency(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def modulation_phase(self) -> float:
        ...
    @modulation_phase.setter
    def modulation_phase(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def nonlinearity_scale(self) -> float:
        ...
    @nonlinearity_scale.setter
    def nonlinearity_scale(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def optical_axis_y(self) -> float:
        ...
    @optical_axis_y.setter
    def optical_axis_y(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def optical_axis_z(self) -> float:
        ...
    @optical_axis_z.setter
    def optical_axis_z(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def optical_transmission(self) -> float:
        ...
    @optical_transmission.setter
    def optical_transmission(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def responsivity(self) -> float:
        ...
    @responsivity.setter
    def responsivity(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def sample_rate(self) -> float:
        ...
    @sample_rate.setter
    def sample_rate(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def samples_per_slot(self) -> int:
        ...
    @samples_per_slot.setter
    def samples_per_slot(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def seed(self) -> int:
        ...
    @seed.setter
    def seed(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def settle_samples(self) -> int:
        ...
    @settle_samples.setter
    def settle_samples(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def start_time(self) -> float:
        ...
    @start_time.setter
    def start_time(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def transimpedance_gain(self) -> float:
        ...
    @transimpedance_gain.setter
    def transimpedance_gain(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class PsdSpot:
    @property
    def cos_led(self) -> float:
        ...
    @property
    def currents(self) -> typing.Annotated[list[float], "FixedSize(4)"]:
        ...
    @property
    def on_sensor(self) -> bool:
        ...
    @property
    def photocurrent(self) -> float:
        ...
    @property
    def power(self) -> float:
        ...
    @property
    def u(self) -> float:
        ...
    @property
    def u_apparent(self) -> float:
        ...
    @property
    def u_ideal(self) -> float:
        ...
    @property
    def v(self) -> float:
        ...
    @property
    def v_apparent(self) -> float:
        ...
    @property
    def v_ideal(self) -> float:
        ...
class PsdNoiseEstimate:
    @property
    def amplitude(self) -> typing.Annotated[list[float], "FixedSize(4)"]:
        ...
    @property
    def amplitude_sigma(self) -> typing.Annotated[list[float], "FixedSize(4)"]:
        ...
    @property
    def correlation_uv(self) -> float:
        ...
    @property
    def sigma_u(self) -> float:
        ...
    @property
    def sigma_v(self) -> float:
        ...
    @property
    def sigma_y(self) -> float:
        ...
    @property
    def sigma_z(self) -> float:
        ...
class PsdCamera:
    @staticmethod
    def led_axis(yaw: typing.SupportsFloat | typing.SupportsIndex, pitch: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        ...
    def __init__(self, options: PsdCameraOptions = ...) -> None:
        ...
    def chain_options(self) -> PsdChainOptions:
        ...
    def electrode_currents(self, u: typing.SupportsFloat | typing.SupportsIndex, v: typing.SupportsFloat | typing.SupportsIndex, photocurrent: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[list[float], "FixedSize(4)"] | None:
        ...
    def expected_position_noise(self, position: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], axis: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"] = ..., chain: PsdChainOptions | None = None) -> PsdNoiseEstimate:
        ...
    def generate(self, led_positions: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], led_axes: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]", "flags.c_contiguous"], first_sample: typing.SupportsInt | typing.SupportsIndex, samples: typing.SupportsInt | typing.SupportsIndex) -> numpy.typing.NDArray[numpy.int16]:
        """
        Raw frames (samples, 4) int16 for LEDs at led_positions (K, 2) with axes (K, 3).
        """
    def generate_dark(self, first_sample: typing.SupportsInt | typing.SupportsIndex, samples: typing.SupportsInt | typing.SupportsIndex) -> numpy.typing.NDArray[numpy.int16]:
        ...
    def ideal_inverse_projection(self, sensor: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    def project(self, position: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    def spot(self, position: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], axis: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"] = ...) -> PsdSpot:
        ...
    @property
    def options(self) -> PsdCameraOptions:
        ...
class PsdNoiseModel:
    def __init__(self, camera: PsdCamera, chain: PsdChainOptions) -> None:
        ...
    def amplitude_statistics(self, lit_currents: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(4)"]) -> tuple[typing.Annotated[list[float], "FixedSize(4)"], typing.Annotated[list[float], "FixedSize(4)"]]:
        """
        (amplitudes, sigmas) of the chain's four channels for lit electrode currents [A].
        """
    def estimate(self, position: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], axis: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"] = ...) -> PsdNoiseEstimate:
        ...
    @property
    def chain_options(self) -> PsdChainOptions:
        ...
class RecoveryOptions:
    def __init__(self) -> None:
        ...
    @property
    def contact_force_threshold(self) -> float:
        ...
    @contact_force_threshold.setter
    def contact_force_threshold(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def led_offset_y(self) -> float:
        ...
    @led_offset_y.setter
    def led_offset_y(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def led_offset_z(self) -> float:
        ...
    @led_offset_z.setter
    def led_offset_z(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_psd_gap(self) -> float:
        ...
    @max_psd_gap.setter
    def max_psd_gap(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def resample_spacing(self) -> float:
        ...
    @resample_spacing.setter
    def resample_spacing(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tangent_min_angle(self) -> float:
        ...
    @tangent_min_angle.setter
    def tangent_min_angle(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tangent_span(self) -> float:
        ...
    @tangent_span.setter
    def tangent_span(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tool_radius(self) -> float:
        ...
    @tool_radius.setter
    def tool_radius(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class PolylineIndex:
    def __init__(self, polyline: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], field: str = 'polyline') -> None:
        ...
    def closest_points(self, points: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"]) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]]:
        ...
    def first_crossing(self, y: typing.SupportsFloat | typing.SupportsIndex, z: typing.SupportsFloat | typing.SupportsIndex, dir_y: typing.SupportsFloat | typing.SupportsIndex, dir_z: typing.SupportsFloat | typing.SupportsIndex, max_distance: typing.SupportsFloat | typing.SupportsIndex) -> float:
        ...
    @property
    def cell_size(self) -> float:
        ...
    @property
    def length(self) -> float:
        ...
    @property
    def segment_count(self) -> int:
        ...
class MaterialSide:
    """
    Members:
    
      below
    
      right
    
      left
    
      above
    """
    __members__: typing.ClassVar[dict[str, MaterialSide]]
    above: typing.ClassVar[MaterialSide]
    below: typing.ClassVar[MaterialSide]
    left: typing.ClassVar[MaterialSide]
    right: typing.ClassVar[MaterialSide]
    @typing.overload
    def __eq__(self, other: MaterialSide) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: MaterialSide) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class UnreachableStretch:
    @property
    def depth(self) -> float:
        ...
    @property
    def end(self) -> float:
        ...
    @property
    def end_y(self) -> float:
        ...
    @property
    def end_z(self) -> float:
        ...
    @property
    def length(self) -> float:
        ...
    @property
    def start(self) -> float:
        ...
    @property
    def start_y(self) -> float:
        ...
    @property
    def start_z(self) -> float:
        ...
class ProbeReachOptions:
    material_side: MaterialSide
    def __init__(self) -> None:
        ...
    @property
    def arc_step(self) -> float:
        ...
    @arc_step.setter
    def arc_step(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def min_depth(self) -> float:
        ...
    @min_depth.setter
    def min_depth(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def sample_fraction(self) -> float:
        ...
    @sample_fraction.setter
    def sample_fraction(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class ProbeReach:
    @property
    def curve(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        ...
    @property
    def probe_radius(self) -> float:
        ...
    @property
    def unreachable(self) -> list[UnreachableStretch]:
        ...
class ContourMetricsOptions:
    material_side: MaterialSide
    orient_frechet: bool
    def __init__(self) -> None:
        ...
    @property
    def corner_angle(self) -> float:
        ...
    @corner_angle.setter
    def corner_angle(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def corner_window(self) -> float:
        ...
    @corner_window.setter
    def corner_window(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def frechet_spacing(self) -> float:
        ...
    @frechet_spacing.setter
    def frechet_spacing(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def hausdorff_densify(self) -> float:
        ...
    @hausdorff_densify.setter
    def hausdorff_densify(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def probe_min_depth(self) -> float:
        ...
    @probe_min_depth.setter
    def probe_min_depth(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def probe_radius(self) -> float:
        ...
    @probe_radius.setter
    def probe_radius(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class ContourMetrics:
    @property
    def corner_excursion(self) -> list[float]:
        ...
    @property
    def corner_index(self) -> list[int]:
        ...
    @property
    def corner_overshoot(self) -> float:
        ...
    @property
    def corner_point(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        ...
    @property
    def frechet(self) -> float:
        ...
    @property
    def hausdorff(self) -> float:
        ...
    @property
    def max(self) -> float:
        ...
    @property
    def mean_offset_y(self) -> float:
        ...
    @property
    def mean_offset_z(self) -> float:
        ...
    @property
    def point_count(self) -> int:
        ...
    @property
    def reversed(self) -> bool:
        ...
    @property
    def rms(self) -> float:
        ...
    @property
    def span_end(self) -> float:
        ...
    @property
    def span_start(self) -> float:
        ...
    @property
    def truth_length(self) -> float:
        ...
    @property
    def unreachable(self) -> list[UnreachableStretch]:
        ...
class TruthComparison:
    @typing.overload
    def __init__(self, truth: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], options: ContourMetricsOptions = ...) -> None:
        ...
    @typing.overload
    def __init__(self, truth: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], options: ContourMetricsOptions, traced: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], margin: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> None:
        ...
    def evaluate(self, recovered: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"]) -> ContourMetrics:
        ...
    @property
    def compared_truth(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        ...
    @property
    def corners(self) -> list[int]:
        ...
    @property
    def options(self) -> ContourMetricsOptions:
        ...
class TargetDeviationOptions:
    material_side: MaterialSide
    def __init__(self) -> None:
        ...
    @property
    def max_normal_distance(self) -> float:
        ...
    @max_normal_distance.setter
    def max_normal_distance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def merge_gap(self) -> float:
        ...
    @merge_gap.setter
    def merge_gap(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def probe_min_depth(self) -> float:
        ...
    @probe_min_depth.setter
    def probe_min_depth(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def probe_radius(self) -> float:
        ...
    @probe_radius.setter
    def probe_radius(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def station_spacing(self) -> float:
        ...
    @station_spacing.setter
    def station_spacing(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tolerance(self) -> float:
        ...
    @tolerance.setter
    def tolerance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class DeviationInterval:
    @property
    def end(self) -> float:
        ...
    @property
    def end_y(self) -> float:
        ...
    @property
    def end_z(self) -> float:
        ...
    @property
    def peak(self) -> float:
        ...
    @property
    def peak_station(self) -> float:
        ...
    @property
    def reachable(self) -> bool:
        ...
    @property
    def start(self) -> float:
        ...
    @property
    def start_y(self) -> float:
        ...
    @property
    def start_z(self) -> float:
        ...
class TargetDeviation:
    @property
    def deviation(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
    @property
    def intervals(self) -> list[DeviationInterval]:
        ...
    @property
    def normal(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        ...
    @property
    def point(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        ...
    @property
    def station(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
    @property
    def unreachable(self) -> list[UnreachableStretch]:
        ...
class TranslationFit:
    @property
    def converged(self) -> bool:
        ...
    @property
    def iterations(self) -> int:
        ...
    @property
    def max_after(self) -> float:
        ...
    @property
    def rms_after(self) -> float:
        ...
    @property
    def translation(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
class FitLoss:
    """
    Members:
    
      linear
    
      huber
    
      cauchy
    """
    __members__: typing.ClassVar[dict[str, FitLoss]]
    cauchy: typing.ClassVar[FitLoss]
    huber: typing.ClassVar[FitLoss]
    linear: typing.ClassVar[FitLoss]
    @typing.overload
    def __eq__(self, other: FitLoss) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: FitLoss) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class CubicNormalization:
    def __init__(self) -> None:
        ...
    @property
    def center_u(self) -> float:
        ...
    @center_u.setter
    def center_u(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def center_v(self) -> float:
        ...
    @center_v.setter
    def center_v(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def scale_u(self) -> float:
        ...
    @scale_u.setter
    def scale_u(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def scale_v(self) -> float:
        ...
    @scale_v.setter
    def scale_v(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class CubicMap:
    @typing.overload
    def __init__(self) -> None:
        ...
    @typing.overload
    def __init__(self, coefficients_y: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(10)"], coefficients_z: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(10)"], mask_y: typing.Annotated[collections.abc.Sequence[bool], "FixedSize(10)"], mask_z: typing.Annotated[collections.abc.Sequence[bool], "FixedSize(10)"], normalization: CubicNormalization) -> None:
        ...
    def evaluate(self, uv: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        """
        Sensor positions (N, 2) [m] -> robot positions (N, 2) [m].
        """
    @property
    def coefficients_y(self) -> typing.Annotated[list[float], "FixedSize(10)"]:
        ...
    @property
    def coefficients_z(self) -> typing.Annotated[list[float], "FixedSize(10)"]:
        ...
    @property
    def kept_terms(self) -> int:
        ...
    @property
    def mask_y(self) -> typing.Annotated[list[bool], "FixedSize(10)"]:
        ...
    @property
    def mask_z(self) -> typing.Annotated[list[bool], "FixedSize(10)"]:
        ...
    @property
    def normalization(self) -> CubicNormalization:
        ...
class FitOptions:
    loss: FitLoss
    normalize: bool
    prune: bool
    def __init__(self) -> None:
        ...
    @property
    def function_tolerance(self) -> float:
        ...
    @function_tolerance.setter
    def function_tolerance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gradient_tolerance(self) -> float:
        ...
    @gradient_tolerance.setter
    def gradient_tolerance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def holdout_fraction(self) -> float:
        ...
    @holdout_fraction.setter
    def holdout_fraction(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def holdout_outlier_threshold(self) -> float:
        ...
    @holdout_outlier_threshold.setter
    def holdout_outlier_threshold(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def loss_scale(self) -> float:
        ...
    @loss_scale.setter
    def loss_scale(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def mask_y(self) -> typing.Annotated[list[bool], "FixedSize(10)"]:
        ...
    @mask_y.setter
    def mask_y(self, arg0: typing.Annotated[collections.abc.Sequence[bool], "FixedSize(10)"]) -> None:
        ...
    @property
    def mask_z(self) -> typing.Annotated[list[bool], "FixedSize(10)"]:
        ...
    @mask_z.setter
    def mask_z(self, arg0: typing.Annotated[collections.abc.Sequence[bool], "FixedSize(10)"]) -> None:
        ...
    @property
    def max_condition_number(self) -> float:
        ...
    @max_condition_number.setter
    def max_condition_number(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_iterations(self) -> int:
        ...
    @max_iterations.setter
    def max_iterations(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def parameter_tolerance(self) -> float:
        ...
    @parameter_tolerance.setter
    def parameter_tolerance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def points_per_block(self) -> int:
        ...
    @points_per_block.setter
    def points_per_block(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def prune_absolute_tolerance(self) -> float:
        ...
    @prune_absolute_tolerance.setter
    def prune_absolute_tolerance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def prune_relative_tolerance(self) -> float:
        ...
    @prune_relative_tolerance.setter
    def prune_relative_tolerance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def seed(self) -> int:
        ...
    @seed.setter
    def seed(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def threads(self) -> int:
        ...
    @threads.setter
    def threads(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class PrunedTerm:
    @property
    def holdout_error_after(self) -> float:
        ...
    @property
    def holdout_error_before(self) -> float:
        ...
    @property
    def holdout_rms_after(self) -> float:
        ...
    @property
    def magnitude(self) -> float:
        ...
    @property
    def output(self) -> int:
        ...
    @property
    def term(self) -> int:
        ...
class SetAsidePoint:
    """
    A held-out calibration point set aside as an outlier.
    """
    @property
    def index(self) -> int:
        ...
    @property
    def residual(self) -> float:
        ...
    @property
    def u(self) -> float:
        ...
    @property
    def v(self) -> float:
        ...
    @property
    def y(self) -> float:
        ...
    @property
    def z(self) -> float:
        ...
class FitReport:
    @property
    def condition_number(self) -> float:
        ...
    @property
    def converged(self) -> bool:
        ...
    @property
    def final_cost(self) -> float:
        ...
    @property
    def holdout_error(self) -> float:
        ...
    @property
    def holdout_error_full(self) -> float:
        ...
    @property
    def holdout_max_residual(self) -> float:
        ...
    @property
    def holdout_outlier_limit(self) -> float:
        ...
    @property
    def holdout_points(self) -> int:
        ...
    @property
    def holdout_rms_residual(self) -> float:
        ...
    @property
    def holdout_set_aside(self) -> list[SetAsidePoint]:
        ...
    @property
    def initial_cost(self) -> float:
        ...
    @property
    def iterations(self) -> int:
        ...
    @property
    def kept_terms(self) -> int:
        ...
    @property
    def kept_y(self) -> typing.Annotated[list[bool], "FixedSize(10)"]:
        ...
    @property
    def kept_z(self) -> typing.Annotated[list[bool], "FixedSize(10)"]:
        ...
    @property
    def max_residual(self) -> float:
        ...
    @property
    def prune_limit(self) -> float:
        ...
    @property
    def prune_rejected(self) -> PrunedTerm:
        ...
    @property
    def pruned(self) -> list[PrunedTerm]:
        ...
    @property
    def rms_residual(self) -> float:
        ...
    @property
    def solver_message(self) -> str:
        ...
    @property
    def term_magnitude_y(self) -> typing.Annotated[list[float], "FixedSize(10)"]:
        ...
    @property
    def term_magnitude_z(self) -> typing.Annotated[list[float], "FixedSize(10)"]:
        ...
    @property
    def training_points(self) -> int:
        ...
class CubicMapFitter:
    def __init__(self, options: FitOptions) -> None:
        ...
    def fit(self, uv: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], yz: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], weights: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], holdout_uv: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], holdout_yz: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"]) -> tuple[CubicMap, FitReport]:
        """
        Fit on uv, yz (N, 2) [m] with weights (N) or empty, held-out points (M, 2) or M = 0; returns (CubicMap, FitReport).
        """
    @property
    def options(self) -> FitOptions:
        ...
class ArmFitOptions:
    fit: FitOptions
    def __init__(self) -> None:
        ...
    @property
    def approach_direction(self) -> typing.Annotated[list[int], "FixedSize(2)"]:
        ...
    @approach_direction.setter
    def approach_direction(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], "FixedSize(2)"]) -> None:
        ...
    @property
    def gap_centre(self) -> typing.Annotated[list[float], "FixedSize(2)"]:
        ...
    @gap_centre.setter
    def gap_centre(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(2)"]) -> None:
        ...
    @property
    def gap_tolerance(self) -> float:
        ...
    @gap_tolerance.setter
    def gap_tolerance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def initial_gap_width(self) -> typing.Annotated[list[float], "FixedSize(2)"]:
        ...
    @initial_gap_width.setter
    def initial_gap_width(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(2)"]) -> None:
        ...
    @property
    def led_offset_y(self) -> float:
        ...
    @led_offset_y.setter
    def led_offset_y(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def led_offset_z(self) -> float:
        ...
    @led_offset_z.setter
    def led_offset_z(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_gap_iterations(self) -> int:
        ...
    @max_gap_iterations.setter
    def max_gap_iterations(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def offset_prior_sigma(self) -> float:
        ...
    @offset_prior_sigma.setter
    def offset_prior_sigma(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def prune_significance(self) -> float:
        ...
    @prune_significance.setter
    def prune_significance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class ArmFitReport:
    @property
    def edge_offset(self) -> typing.Annotated[list[float], "FixedSize(2)"]:
        ...
    @property
    def gap_iterations(self) -> int:
        ...
    @property
    def gap_width(self) -> typing.Annotated[list[float], "FixedSize(2)"]:
        ...
    @property
    def gaps_converged(self) -> bool:
        ...
    @property
    def holdout_edge_offset(self) -> typing.Annotated[list[float], "FixedSize(2)"]:
        ...
    @property
    def holdout_residuals(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        ...
    @property
    def map(self) -> FitReport:
        ...
    @property
    def residuals(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        ...
class FusionOptions:
    """
    Options of the encoder/PSD fusion (SI units).
    """
    fit_frame_offset: bool
    smooth_residual: bool
    def __init__(self) -> None:
        ...
    @property
    def bin_duration(self) -> float:
        ...
    @bin_duration.setter
    def bin_duration(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def frame_offset_prior(self) -> float:
        ...
    @frame_offset_prior.setter
    def frame_offset_prior(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def huber_threshold(self) -> float:
        ...
    @huber_threshold.setter
    def huber_threshold(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def led_offset_y(self) -> float:
        ...
    @led_offset_y.setter
    def led_offset_y(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def led_offset_z(self) -> float:
        ...
    @led_offset_z.setter
    def led_offset_z(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_iterations(self) -> int:
        ...
    @max_iterations.setter
    def max_iterations(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def min_valid_fraction(self) -> float:
        ...
    @min_valid_fraction.setter
    def min_valid_fraction(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def min_valid_samples(self) -> int:
        ...
    @min_valid_samples.setter
    def min_valid_samples(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def outlier_gate(self) -> float:
        ...
    @outlier_gate.setter
    def outlier_gate(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def prior_deadband_minus(self) -> typing.Annotated[list[float], "FixedSize(2)"]:
        ...
    @prior_deadband_minus.setter
    def prior_deadband_minus(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(2)"]) -> None:
        ...
    @property
    def prior_deadband_plus(self) -> typing.Annotated[list[float], "FixedSize(2)"]:
        ...
    @prior_deadband_plus.setter
    def prior_deadband_plus(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(2)"]) -> None:
        ...
    @property
    def reversal_threshold(self) -> float:
        ...
    @reversal_threshold.setter
    def reversal_threshold(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def smoother_lag(self) -> float:
        ...
    @smoother_lag.setter
    def smoother_lag(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def start_decimation(self) -> int:
        ...
    @start_decimation.setter
    def start_decimation(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class FusionSource:
    """
    Members:
    
      fused
    
      encoder
    
      psd
    """
    __members__: typing.ClassVar[dict[str, FusionSource]]
    encoder: typing.ClassVar[FusionSource]
    fused: typing.ClassVar[FusionSource]
    psd: typing.ClassVar[FusionSource]
    @typing.overload
    def __eq__(self, other: FusionSource) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: FusionSource) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class JointBacklashEstimate:
    """
    Identified backlash of one joint [rad].
    """
    minus_observed: bool
    plus_observed: bool
    def __init__(self) -> None:
        ...
    @property
    def deadband_minus(self) -> float:
        ...
    @deadband_minus.setter
    def deadband_minus(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def deadband_plus(self) -> float:
        ...
    @deadband_plus.setter
    def deadband_plus(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def initial_gap(self) -> float:
        ...
    @initial_gap.setter
    def initial_gap(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def reversals(self) -> int:
        ...
    @reversals.setter
    def reversals(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class FusionResult:
    @property
    def backlash(self) -> typing.Annotated[list[JointBacklashEstimate], "FixedSize(2)"]:
        ...
    @property
    def converged(self) -> bool:
        ...
    @property
    def corrected_tool_centre(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        ...
    @property
    def encoder_noise(self) -> float:
        ...
    @property
    def frame_offset(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def iterations(self) -> int:
        ...
    @property
    def joints(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        ...
    @property
    def psd_noise(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def reason(self) -> str:
        ...
    @property
    def residual_rms_corrected(self) -> float:
        ...
    @property
    def residual_rms_encoder(self) -> float:
        ...
    @property
    def residual_walk(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def source(self) -> FusionSource:
        ...
    @property
    def tool_centre(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        ...
    @property
    def valid_fraction(self) -> float:
        ...
class Fusion:
    """
    Backlash identification + RTS blend of the encoder and PSD paths.
    """
    def __init__(self, arm: Arm, options: FusionOptions) -> None:
        ...
    def run(self, tick_time: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], encoder_joints: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], encoder_quantum: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], psd_time: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], psd_led: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], psd_weight: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]) -> FusionResult:
        """
        Identify the backlash and frame offset, then blend; see psdtrace/fusion.hpp.
        """
    @property
    def options(self) -> FusionOptions:
        ...
class OnlineEstimatorOptions:
    """
    Options of the online estimator (SI units).
    """
    def __init__(self) -> None:
        ...
    @property
    def deadband_bound(self) -> float:
        ...
    @deadband_bound.setter
    def deadband_bound(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def deadband_minus(self) -> typing.Annotated[list[float], "FixedSize(2)"]:
        ...
    @deadband_minus.setter
    def deadband_minus(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(2)"]) -> None:
        ...
    @property
    def deadband_plus(self) -> typing.Annotated[list[float], "FixedSize(2)"]:
        ...
    @deadband_plus.setter
    def deadband_plus(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(2)"]) -> None:
        ...
    @property
    def deadband_prior_std(self) -> float:
        ...
    @deadband_prior_std.setter
    def deadband_prior_std(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def deadband_walk(self) -> float:
        ...
    @deadband_walk.setter
    def deadband_walk(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def encoder_quantum(self) -> typing.Annotated[list[float], "FixedSize(2)"]:
        ...
    @encoder_quantum.setter
    def encoder_quantum(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(2)"]) -> None:
        ...
    @property
    def gap_float_per_motion(self) -> float:
        ...
    @gap_float_per_motion.setter
    def gap_float_per_motion(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gap_walk(self) -> float:
        ...
    @gap_walk.setter
    def gap_walk(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gap_walk_per_width(self) -> float:
        ...
    @gap_walk_per_width.setter
    def gap_walk_per_width(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def led_offset_y(self) -> float:
        ...
    @led_offset_y.setter
    def led_offset_y(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def led_offset_z(self) -> float:
        ...
    @led_offset_z.setter
    def led_offset_z(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def led_slot(self) -> int:
        ...
    @led_slot.setter
    def led_slot(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_sample_age(self) -> float:
        ...
    @max_sample_age.setter
    def max_sample_age(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def noise_intensity_exponent(self) -> float:
        ...
    @noise_intensity_exponent.setter
    def noise_intensity_exponent(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def noise_window(self) -> float:
        ...
    @noise_window.setter
    def noise_window(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def outlier_gate(self) -> float:
        ...
    @outlier_gate.setter
    def outlier_gate(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def psd_noise(self) -> float:
        ...
    @psd_noise.setter
    def psd_noise(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def reacquire_samples(self) -> int:
        ...
    @reacquire_samples.setter
    def reacquire_samples(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class OnlineUpdate:
    """
    Members:
    
      accepted
    
      invalid
    
      outlier
    
      other_led
    
      too_old
    
      not_started
    """
    __members__: typing.ClassVar[dict[str, OnlineUpdate]]
    accepted: typing.ClassVar[OnlineUpdate]
    invalid: typing.ClassVar[OnlineUpdate]
    not_started: typing.ClassVar[OnlineUpdate]
    other_led: typing.ClassVar[OnlineUpdate]
    outlier: typing.ClassVar[OnlineUpdate]
    too_old: typing.ClassVar[OnlineUpdate]
    @typing.overload
    def __eq__(self, other: OnlineUpdate) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: OnlineUpdate) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class OnlineStatus:
    """
    Members:
    
      encoders_only
    
      tracking
    
      dropout
    """
    __members__: typing.ClassVar[dict[str, OnlineStatus]]
    dropout: typing.ClassVar[OnlineStatus]
    encoders_only: typing.ClassVar[OnlineStatus]
    tracking: typing.ClassVar[OnlineStatus]
    @typing.overload
    def __eq__(self, other: OnlineStatus) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: OnlineStatus) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class OnlineEstimate:
    """
    The online estimate after a tick.
    """
    def __init__(self) -> None:
        ...
    @property
    def accepted(self) -> int:
        ...
    @property
    def deadband_minus(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def deadband_plus(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def gap(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def joints(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def led(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def led_covariance(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 2]"]:
        ...
    @property
    def psd_noise(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def rejected(self) -> int:
        ...
    @property
    def status(self) -> OnlineStatus:
        ...
    @property
    def time(self) -> float:
        ...
    @property
    def tool_centre(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def tool_centre_covariance(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 2]"]:
        ...
class OnlineEstimator:
    """
    Causal backlash-aware EKF of the tool centre (per tick, no heap).
    """
    def __init__(self, arm: PanTiltArmOptions, options: OnlineEstimatorOptions) -> None:
        ...
    def estimate(self) -> OnlineEstimate:
        ...
    def reset(self) -> None:
        ...
    def tick(self, time: typing.SupportsFloat | typing.SupportsIndex, encoder_joints: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"]) -> bool:
        ...
    def update(self, sample_time: typing.SupportsFloat | typing.SupportsIndex, led: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], intensity: typing.SupportsFloat | typing.SupportsIndex, valid: bool, led_slot: typing.SupportsInt | typing.SupportsIndex = 0) -> OnlineUpdate:
        ...
    @property
    def covariance(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
        ...
    @property
    def options(self) -> OnlineEstimatorOptions:
        ...
    @property
    def started(self) -> bool:
        ...
    @property
    def state(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
class OnlineTrack:
    @property
    def accepted(self) -> int:
        ...
    @property
    def deadband_minus(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        ...
    @property
    def deadband_plus(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        ...
    @property
    def gap(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        ...
    @property
    def led(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        ...
    @property
    def rejected(self) -> int:
        ...
    @property
    def status(self) -> typing.Annotated[numpy.typing.NDArray[numpy.uint8], "[m, 1]"]:
        ...
    @property
    def tool_centre(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        ...
    @property
    def tool_centre_covariance(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 4]"]:
        ...
class ArmType:
    """
    Members:
    
      pan_tilt
    
      planar_2r
    """
    __members__: typing.ClassVar[dict[str, ArmType]]
    pan_tilt: typing.ClassVar[ArmType]
    planar_2r: typing.ClassVar[ArmType]
    @typing.overload
    def __eq__(self, other: ArmType) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: ArmType) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class EncoderSide:
    """
    Members:
    
      motor
    
      joint
    """
    __members__: typing.ClassVar[dict[str, EncoderSide]]
    joint: typing.ClassVar[EncoderSide]
    motor: typing.ClassVar[EncoderSide]
    @typing.overload
    def __eq__(self, other: EncoderSide) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: EncoderSide) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class ForceAxes:
    """
    Members:
    
      tool
    
      robot
    """
    __members__: typing.ClassVar[dict[str, ForceAxes]]
    robot: typing.ClassVar[ForceAxes]
    tool: typing.ClassVar[ForceAxes]
    @typing.overload
    def __eq__(self, other: ForceAxes) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: ForceAxes) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class ControlStop:
    """
    Members:
    
      none
    
      end_of_travel
    
      follower
    
      position_limit
    
      joint_limit
    
      force_limit
    
      start_position
    
      bad_measurement
    """
    __members__: typing.ClassVar[dict[str, ControlStop]]
    bad_measurement: typing.ClassVar[ControlStop]
    end_of_travel: typing.ClassVar[ControlStop]
    follower: typing.ClassVar[ControlStop]
    force_limit: typing.ClassVar[ControlStop]
    joint_limit: typing.ClassVar[ControlStop]
    none: typing.ClassVar[ControlStop]
    position_limit: typing.ClassVar[ControlStop]
    start_position: typing.ClassVar[ControlStop]
    @typing.overload
    def __eq__(self, other: ControlStop) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: ControlStop) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class JointOptions:
    encoder_side: EncoderSide
    def __init__(self) -> None:
        ...
    @property
    def deadband_minus(self) -> float:
        ...
    @deadband_minus.setter
    def deadband_minus(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def deadband_plus(self) -> float:
        ...
    @deadband_plus.setter
    def deadband_plus(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def encoder_counts_per_revolution(self) -> int:
        ...
    @encoder_counts_per_revolution.setter
    def encoder_counts_per_revolution(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def gear_ratio(self) -> float:
        ...
    @gear_ratio.setter
    def gear_ratio(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max(self) -> float:
        ...
    @max.setter
    def max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_rate(self) -> float:
        ...
    @max_rate.setter
    def max_rate(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def min(self) -> float:
        ...
    @min.setter
    def min(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def sign(self) -> int:
        ...
    @sign.setter
    def sign(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def travel_per_revolution(self) -> float:
        ...
    @travel_per_revolution.setter
    def travel_per_revolution(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def zero_offset(self) -> float:
        ...
    @zero_offset.setter
    def zero_offset(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class ForceCalibration:
    axes: ForceAxes
    def __init__(self) -> None:
        ...
    @property
    def adc_bits(self) -> int:
        ...
    @adc_bits.setter
    def adc_bits(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def counts_to_newton(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 2]"]:
        """
        M, 2x2 [N/count]: F_sensor = M (counts - offset_counts)
        """
    @counts_to_newton.setter
    def counts_to_newton(self, arg1: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 2]"]) -> None:
        ...
    @property
    def full_scale(self) -> float:
        ...
    @full_scale.setter
    def full_scale(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def offset_counts(self) -> typing.Annotated[list[float], "FixedSize(2)"]:
        ...
    @offset_counts.setter
    def offset_counts(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(2)"]) -> None:
        ...
class SoftLimits:
    def __init__(self) -> None:
        ...
    @property
    def force_limit(self) -> float:
        ...
    @force_limit.setter
    def force_limit(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_speed(self) -> float:
        ...
    @max_speed.setter
    def max_speed(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def y_max(self) -> float:
        ...
    @y_max.setter
    def y_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def y_min(self) -> float:
        ...
    @y_min.setter
    def y_min(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def z_max(self) -> float:
        ...
    @z_max.setter
    def z_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def z_min(self) -> float:
        ...
    @z_min.setter
    def z_min(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class SerialOptions:
    def __init__(self) -> None:
        ...
    @property
    def baud_rate(self) -> int:
        ...
    @baud_rate.setter
    def baud_rate(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def hello_timeout(self) -> float:
        ...
    @hello_timeout.setter
    def hello_timeout(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def telemetry_timeout(self) -> float:
        ...
    @telemetry_timeout.setter
    def telemetry_timeout(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def watchdog_periods(self) -> int:
        ...
    @watchdog_periods.setter
    def watchdog_periods(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class RunOptions:
    def __init__(self) -> None:
        ...
    @property
    def control_rate(self) -> float:
        ...
    @control_rate.setter
    def control_rate(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_duration(self) -> float:
        ...
    @max_duration.setter
    def max_duration(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def start_tolerance(self) -> float:
        ...
    @start_tolerance.setter
    def start_tolerance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def start_y(self) -> float:
        ...
    @start_y.setter
    def start_y(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class ControllerOptions:
    arm: ArmType
    follower: FollowerOptions
    force_sensor: ForceCalibration
    limits: SoftLimits
    pan_tilt: PanTiltArmOptions
    planar_2r: Planar2RArmOptions
    psd: PsdChainOptions
    run: RunOptions
    def __init__(self) -> None:
        ...
    @property
    def joints(self) -> list[JointOptions]:
        """
        The arm's joints in wire order (copies; assign the list back).
        """
    @joints.setter
    def joints(self, arg1: collections.abc.Sequence[JointOptions]) -> None:
        ...
    @property
    def led_offset_y(self) -> float:
        ...
    @led_offset_y.setter
    def led_offset_y(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def led_offset_z(self) -> float:
        ...
    @led_offset_z.setter
    def led_offset_z(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def linear_axis_gain(self) -> float:
        ...
    @linear_axis_gain.setter
    def linear_axis_gain(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tool_radius(self) -> float:
        ...
    @tool_radius.setter
    def tool_radius(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class PositionReference:
    """
    Members:
    
      encoder
    
      estimate
    """
    __members__: typing.ClassVar[dict[str, PositionReference]]
    encoder: typing.ClassVar[PositionReference]
    estimate: typing.ClassVar[PositionReference]
    @typing.overload
    def __eq__(self, other: PositionReference) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: PositionReference) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class PlantOptions:
    arm: PanTiltArmOptions
    camera: PsdCameraOptions
    contact: ContactOptions
    fast_psd: bool
    force_sensor: ForceSensorOptions
    linear_x: DriveOptions
    pan: DriveOptions
    tilt: DriveOptions
    @staticmethod
    def preset(name: str) -> PlantOptions:
        ...
    def __init__(self) -> None:
        ...
    @property
    def control_rate(self) -> float:
        ...
    @control_rate.setter
    def control_rate(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def led_offset_y(self) -> float:
        ...
    @led_offset_y.setter
    def led_offset_y(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def led_offset_z(self) -> float:
        ...
    @led_offset_z.setter
    def led_offset_z(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def linear_x_lead(self) -> float:
        ...
    @linear_x_lead.setter
    def linear_x_lead(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def physics_rate(self) -> float:
        ...
    @physics_rate.setter
    def physics_rate(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def seed(self) -> int:
        ...
    @seed.setter
    def seed(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class Plant:
    def __init__(self, options: PlantOptions, contour: Contour) -> None:
        ...
    def chain_options(self) -> PsdChainOptions:
        ...
    def encoder_joint_angles(self, counts: typing.Annotated[collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], "FixedSize(3)"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    def force_in_robot_axes(self, counts: typing.Annotated[collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], "FixedSize(2)"], joints: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    def replay(self, joint_rate_commands: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.c_contiguous"]) -> dict:
        """
        Open loop: one control tick per row of joint-rate commands, (N, 3) in wire order (linear_x, pan, tilt) or (N, 2) (pan, tilt).
        """
    def reset(self, joints: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], gap_position: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"] = ...) -> None:
        ...
    def reset_at(self, tool_centre: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], gap_position: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"] = ...) -> None:
        ...
    def set_led_enable_mask(self, mask: typing.SupportsInt | typing.SupportsIndex) -> None:
        """
        LEDs lit from the next tick on (bit k: LED slot k); all lit after reset.
        """
    def step(self, joint_rate_command: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]) -> dict:
        """
        One control tick with the joint-rate command [rad/s]: the device frame and the truth.
        """
    @property
    def arm(self) -> PanTiltArm:
        ...
    @property
    def camera(self) -> PsdCamera:
        ...
    @property
    def led_enable_mask(self) -> int:
        ...
    @property
    def options(self) -> PlantOptions:
        ...
    @property
    def raw_frames_per_tick(self) -> int:
        ...
    @property
    def substeps_per_tick(self) -> int:
        ...
    @property
    def time(self) -> float:
        ...
class ClosedLoopOptions:
    record_raw_psd: bool
    def __init__(self) -> None:
        ...
    @property
    def gap_position_pan(self) -> float:
        ...
    @gap_position_pan.setter
    def gap_position_pan(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gap_position_tilt(self) -> float:
        ...
    @gap_position_tilt.setter
    def gap_position_tilt(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_duration(self) -> float:
        ...
    @max_duration.setter
    def max_duration(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def start_clearance(self) -> float:
        ...
    @start_clearance.setter
    def start_clearance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def start_y(self) -> float:
        ...
    @start_y.setter
    def start_y(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class ClosedLoop:
    @typing.overload
    def __init__(self, plant: PlantOptions, contour: Contour, controller: ControllerOptions, options: ClosedLoopOptions) -> None:
        """
        The plant (the device's truth) driven by a controller built from a robot description.
        """
    @typing.overload
    def __init__(self, plant: PlantOptions, contour: Contour, follower: FollowerOptions, options: ClosedLoopOptions) -> None:
        """
        The plant driven by the controller its own description implies (nominal_controller_options).
        """
    def advance(self, ticks: typing.SupportsInt | typing.SupportsIndex) -> int:
        ...
    def record(self) -> dict:
        """
        Per-tick record as {group: {name: array}} (copies).
        """
    def record_tail(self, first_tick: typing.SupportsInt | typing.SupportsIndex, first_psd: typing.SupportsInt | typing.SupportsIndex) -> dict:
        """
        As record(), from tick `first_tick` and PSD sample `first_psd` on, without psd_raw (for a live view).
        """
    def use_estimator(self, calibration: CubicMap, options: OnlineEstimatorOptions, reference: PositionReference) -> None:
        """
        The controller's online estimator (before the first tick).
        """
    @property
    def chain_options(self) -> PsdChainOptions:
        ...
    @property
    def end_reason(self) -> str:
        ...
    @property
    def finished(self) -> bool:
        ...
    @property
    def max_ticks(self) -> int:
        ...
    @property
    def measured_tip(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def measured_tool_centre(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def safety_stop(self) -> bool:
        ...
    @property
    def start_position(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def stop(self) -> ControlStop:
        ...
    @property
    def time(self) -> float:
        ...
class ControllerRecord:
    def __init__(self) -> None:
        ...
    def __len__(self) -> int:
        ...
    def tail(self, first_tick: typing.SupportsInt | typing.SupportsIndex, first_psd: typing.SupportsInt | typing.SupportsIndex) -> dict:
        """
        As to_dict(), from tick `first_tick` and PSD sample `first_psd` on (for a live view).
        """
    def to_dict(self) -> dict:
        """
        {telemetry, follower, psd[, estimate]} in the recording's layout (copies).
        """
    @property
    def joint_count(self) -> int:
        ...
class Controller:
    @typing.overload
    def __init__(self, options: ControllerOptions) -> None:
        ...
    @typing.overload
    def __init__(self, plant: PlantOptions, follower: FollowerOptions) -> None:
        """
        Deprecated: the nominal controller of a simulated plant (no start check); use ControllerOptions.
        """
    def reset(self) -> None:
        ...
    def set_chain_options(self, options: PsdChainOptions) -> None:
        """
        Replace the PSD chain's options (e.g. measured dark offsets and min_intensity) before the first tick.
        """
    def set_force_offset(self, offset_counts: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(2)"]) -> None:
        """
        Replace the force sensor's zero reading [counts] (the preflight's tare) before the first tick.
        """
    def step(self, time: typing.SupportsFloat | typing.SupportsIndex, encoder_counts: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], force_counts: typing.Annotated[numpy.typing.ArrayLike, numpy.int32], psd_raw: typing.Annotated[numpy.typing.ArrayLike, numpy.int16] | None = None, psd_amplitude: typing.Annotated[numpy.typing.ArrayLike, numpy.float64] | None = None, psd_led: typing.Annotated[numpy.typing.ArrayLike, numpy.int32] | None = None, psd_time: typing.Annotated[numpy.typing.ArrayLike, numpy.float64] | None = None, record: ControllerRecord | None = None) -> numpy.typing.NDArray[numpy.float64]:
        """
        One control tick from a device frame; returns the joint rates to command in wire order. With `record`, the tick is appended to it.
        """
    def use_estimator(self, calibration: CubicMap, options: OnlineEstimatorOptions, reference: PositionReference) -> None:
        """
        Run the online estimator each tick (before the first step); pan_tilt only.
        """
    @property
    def chain_options(self) -> PsdChainOptions:
        ...
    @property
    def estimate(self) -> OnlineEstimate:
        """
        The last tick's online estimate.
        """
    @property
    def finished(self) -> bool:
        ...
    @property
    def joint_count(self) -> int:
        ...
    @property
    def options(self) -> ControllerOptions:
        ...
    @property
    def position_reference(self) -> PositionReference:
        ...
    @property
    def psd_overflows(self) -> int:
        ...
    @property
    def safety_stop(self) -> bool:
        ...
    @property
    def state(self) -> FollowerState:
        ...
    @property
    def stop(self) -> ControlStop:
        ...
    @property
    def stop_message(self) -> str:
        ...
class DeviceSimOptions:
    device_id: str
    firmware_version: str
    force_limit_enabled: bool
    lockstep: bool
    def __init__(self) -> None:
        ...
    @property
    def encoder_counts_per_revolution(self) -> list[int]:
        ...
    @encoder_counts_per_revolution.setter
    def encoder_counts_per_revolution(self, arg0: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex]) -> None:
        ...
    @property
    def force_adc_bits(self) -> int:
        ...
    @force_adc_bits.setter
    def force_adc_bits(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def force_channel_count(self) -> int:
        ...
    @force_channel_count.setter
    def force_channel_count(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def force_limit_adc(self) -> int:
        ...
    @force_limit_adc.setter
    def force_limit_adc(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def led_modulation_frequency(self) -> float:
        ...
    @led_modulation_frequency.setter
    def led_modulation_frequency(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def led_slot_count(self) -> int:
        ...
    @led_slot_count.setter
    def led_slot_count(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def lockstep_timeout(self) -> float:
        ...
    @lockstep_timeout.setter
    def lockstep_timeout(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def psd_adc_bits(self) -> int:
        ...
    @psd_adc_bits.setter
    def psd_adc_bits(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def psd_sample_rate(self) -> float:
        ...
    @psd_sample_rate.setter
    def psd_sample_rate(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def psd_samples_per_slot(self) -> int:
        ...
    @psd_samples_per_slot.setter
    def psd_samples_per_slot(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def psd_samples_per_telemetry(self) -> int:
        ...
    @psd_samples_per_telemetry.setter
    def psd_samples_per_telemetry(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def watchdog_periods(self) -> int:
        ...
    @watchdog_periods.setter
    def watchdog_periods(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class DeviceSimReport:
    @property
    def commands_received(self) -> int:
        ...
    @property
    def error(self) -> str:
        ...
    @property
    def force_limit_stops(self) -> int:
        ...
    @property
    def host_stops(self) -> int:
        ...
    @property
    def max_lateness(self) -> float:
        ...
    @property
    def motors_enabled(self) -> bool:
        ...
    @property
    def overruns(self) -> int:
        ...
    @property
    def periods(self) -> int:
        ...
    @property
    def plant_steps(self) -> int:
        ...
    @property
    def rejected_commands(self) -> int:
        ...
    @property
    def session(self) -> bool:
        ...
    @property
    def telemetry_dropped(self) -> int:
        ...
    @property
    def tx_overflows(self) -> int:
        ...
    @property
    def watchdog_stops(self) -> int:
        ...
class DeviceSim:
    def __init__(self, plant: Plant, options: DeviceSimOptions) -> None:
        ...
    def serve(self, fd: typing.SupportsInt | typing.SupportsIndex) -> DeviceSimReport:
        """
        Serve on fd until stop(), SIGINT or SIGTERM; the report.
        """
    def stop(self) -> None:
        ...
def _position_from_currents(currents: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 4]", "flags.c_contiguous"], active_length_u: typing.SupportsFloat | typing.SupportsIndex, active_length_v: typing.SupportsFloat | typing.SupportsIndex, formula: PsdFormula) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
    ...
def align_to_ticks(time: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], position: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], valid: typing.Annotated[numpy.typing.ArrayLike, numpy.bool], tick_time: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], max_gap: typing.SupportsFloat | typing.SupportsIndex) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"], numpy.typing.NDArray[numpy.bool]]:
    """
    Valid LED samples interpolated at the tick times: (position (N, 2), valid (N,)).
    """
def arc_length(points: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
    """
    Cumulative arc length [m] at each point of a polyline (N, 2).
    """
def backlash_path_cost(arm: Arm, led_offset: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], encoder_joints: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], bin_tick: typing.Annotated[numpy.typing.NDArray[numpy.int32], "[m, 1]"], bin_fraction: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], bin_led: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], bin_scale: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], noise: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], huber_threshold: typing.SupportsFloat | typing.SupportsIndex, parameters: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[8, 1]"]) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]]:
    """
    The fusion identification's residuals (2K) and hand-written Jacobian (2K, 8); see psdtrace/fusion.hpp.
    """
def contact_path(time: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], encoder_joints: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], force: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], following: typing.Annotated[numpy.typing.ArrayLike, numpy.bool], tool_centre: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], options: RecoveryOptions) -> dict:
    ...
def contour_metrics(recovered: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], truth: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], options: ContourMetricsOptions = ...) -> ContourMetrics:
    ...
def covered_span(curve: PolylineIndex, points: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
    ...
def cubic_term_names() -> list[str]:
    """
    Names of the 10 terms in storage order: 1, u, v, u^2, u*v, v^2, u^3, u^2*v, u*v^2, v^3.
    """
def cubic_term_powers() -> typing.Annotated[list[typing.Annotated[list[int], "FixedSize(2)"]], "FixedSize(10)"]:
    """
    (power of u, power of v) of the 10 terms, in storage order.
    """
def cut_to_span(polyline: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], start: typing.SupportsFloat | typing.SupportsIndex, end: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
    ...
def deviation_along_target(recovered: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], target: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], options: TargetDeviationOptions = ...) -> TargetDeviation:
    ...
def deviation_intervals(station: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], deviation: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], tolerance: typing.SupportsFloat | typing.SupportsIndex, merge_gap: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> list[DeviationInterval]:
    ...
def discrete_frechet_distance(a: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], b: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"]) -> float:
    ...
def encoder_counts_to_joint_angle(counts: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], counts_per_revolution: typing.SupportsFloat | typing.SupportsIndex, gear_ratio: typing.SupportsFloat | typing.SupportsIndex) -> typing.Any:
    """
    Motor-shaft encoder counts -> joint angle [rad]: 2 pi counts / (C N).
    """
def encoder_quantum(joint: JointOptions) -> float:
    """
    One encoder count in joint units [rad or m] (travel per revolution over the counts per joint revolution).
    """
def encoder_tool_centres(arm: Arm, encoder_joints: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
    """
    Forward kinematics of the encoder joint angles (N, 2) [m].
    """
def find_corners(polyline: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], corner_angle: typing.SupportsFloat | typing.SupportsIndex) -> list[int]:
    ...
def first_arm_joint(arm: ArmType) -> int:
    """
    Wire index of the arm's first kinematic joint (pan_tilt: 1, planar_2r: 0).
    """
def fit_arm_calibration(arm: Arm, options: ArmFitOptions, uv: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], joints: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], weights: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], holdout_uv: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], holdout_joints: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"]) -> tuple[CubicMap, ArmFitReport]:
    """
    Arm-carried calibration: the cubic map jointly with one edge offset per joint (fitted points uv, encoder joints (N, 2)), gap widths from the other-direction points (M, 2); returns (CubicMap, ArmFitReport).
    """
def fit_translation(recovered: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], truth: PolylineIndex, translate_z: bool = True, max_iterations: typing.SupportsInt | typing.SupportsIndex = 200, tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-08) -> TranslationFit:
    ...
def follower_is_following(state: FollowerState) -> bool:
    """
    True for follow, uphill, downhill, wall_rising, edge_falling.
    """
def follower_is_terminal(state: FollowerState) -> bool:
    """
    True for done and the stopped_* states.
    """
def force_lsb(sensor: ForceCalibration) -> float:
    """
    One count of the force ADC [N]: full_scale / 2^(adc_bits - 1).
    """
def frechet_distance(a: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], b: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], spacing: typing.SupportsFloat | typing.SupportsIndex) -> float:
    ...
def hausdorff_distance(a: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], b: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], densify: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> float:
    ...
def joint_count(arm: ArmType) -> int:
    """
    Joints of an arm on the wire.
    """
def joint_names(arm: ArmType) -> list[str]:
    """
    Joint names of an arm in wire order.
    """
def joint_positions(options: ControllerOptions, encoder_counts: typing.Annotated[numpy.typing.ArrayLike, numpy.int64]) -> numpy.typing.NDArray[numpy.float64]:
    """
    Joint positions in wire order [rad or m] from the encoder counts (the Controller's own conversion).
    """
def joint_rates_from_velocity(arm: Arm, joints: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], tool_centre_velocity: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], min_conditioning: typing.SupportsFloat | typing.SupportsIndex = 1e-06) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
    """
    Joint rates [rad/s] solving J(joints) q' = tool_centre_velocity [m/s].
    """
def joint_torques_from_tip_force(arm: Arm, joints: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], force: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
    """
    Deprecated: the old name of joint_torques_from_tool_centre_force (one release).
    """
def joint_torques_from_tool_centre_force(arm: Arm, joints: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], force: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
    """
    Joint torques [N m] balancing a force (Fy, Fz) [N] at the tool centre: J^T F.
    """
def led_position(arm: Arm, joints: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], led_offset: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
    """
    Position (y, z) [m] of the LED at led_offset (y, z) in the tool frame: forward(joints) + R(tool_angle) led_offset (the same as tool_point_position).
    """
def measure_dark_offsets(dark_frames: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 4]", "flags.c_contiguous"]) -> typing.Annotated[list[float], "FixedSize(4)"]:
    """
    Per-channel mean of raw frames (N, 4) taken with every LED off.
    """
def modulation_cycles(modulation_frequency: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], sample_rate: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], phase: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], sample: typing.Annotated[numpy.typing.ArrayLike, numpy.int64]) -> typing.Any:
    ...
def nominal_controller_options(plant: PlantOptions, follower: FollowerOptions, start_y: typing.SupportsFloat | typing.SupportsIndex, max_duration: typing.SupportsFloat | typing.SupportsIndex) -> ControllerOptions:
    """
    The controller options a simulation config implies (nominal values, no truth).
    """
@typing.overload
def online_estimator_options(plant: PlantOptions) -> OnlineEstimatorOptions:
    """
    OnlineEstimatorOptions from a simulation config's robot: pan/tilt deadbands, encoder quantum, LED offset.
    """
@typing.overload
def online_estimator_options(controller: ControllerOptions) -> OnlineEstimatorOptions:
    """
    OnlineEstimatorOptions from a robot description: pan/tilt nominal deadbands (0 if unknown), encoder quantum, LED offset.
    """
def probe_reachable(points: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], probe_radius: typing.SupportsFloat | typing.SupportsIndex, options: ProbeReachOptions = ...) -> ProbeReach:
    """
    The contour as a disc probe of radius probe_radius [m] can touch it (the morphological opening of the free space), and the stretches it cannot reach.
    """
def psd_tool_centres(arm: Arm, led_position: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], encoder_joints: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], led_offset_y: typing.SupportsFloat | typing.SupportsIndex, led_offset_z: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
    """
    Tool centres of LED positions through the LED offset.
    """
def recover_encoder_path(arm: Arm, time: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], encoder_joints: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], force: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], following: typing.Annotated[numpy.typing.ArrayLike, numpy.bool], options: RecoveryOptions) -> dict:
    ...
def recover_psd_path(arm: Arm, time: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], encoder_joints: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], force: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], following: typing.Annotated[numpy.typing.ArrayLike, numpy.bool], led_time: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], led_position: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], led_valid: typing.Annotated[numpy.typing.ArrayLike, numpy.bool], options: RecoveryOptions) -> dict:
    ...
def resample_by_count(points: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], count: typing.SupportsInt | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
    """
    `count` points evenly spaced in arc length, both ends kept.
    """
def resample_by_spacing(points: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], spacing: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
    """
    ceil(L / spacing) + 1 points evenly spaced in arc length, both ends kept.
    """
def run_online_estimator(arm: PanTiltArmOptions, options: OnlineEstimatorOptions, tick_time: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], encoder_joints: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], psd_time: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], psd_led: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]", "flags.c_contiguous"], psd_intensity: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], psd_valid: typing.Annotated[numpy.typing.NDArray[numpy.uint8], "[m, 1]"], psd_led_slot: typing.Annotated[numpy.typing.NDArray[numpy.int32], "[m, 1]"]) -> OnlineTrack:
    """
    The online estimator over a whole recording, causally; see psdtrace/online_estimator.hpp.
    """
def slot_led(options: PsdChainOptions, slots: typing.Annotated[numpy.typing.ArrayLike, numpy.int64]) -> numpy.typing.NDArray[numpy.int32]:
    """
    The LED lit in each LED slot index (N,) (the chain's own rule).
    """
def slot_time(options: PsdChainOptions, slots: typing.Annotated[numpy.typing.ArrayLike, numpy.int64]) -> numpy.typing.NDArray[numpy.float64]:
    """
    Centre of the averaging window of each LED slot index (N,) [s].
    """
def smooth_random_walk(time: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], values: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], variance: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], rate: typing.SupportsFloat | typing.SupportsIndex, gate: typing.SupportsFloat | typing.SupportsIndex = 1000000000.0) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
    """
    The fusion's RTS smoother of a random walk observed in white noise (see psdtrace/fusion.hpp).
    """
def square_wave(cycles: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> typing.Any:
    """
    The LED modulation at a number of cycles: +1 on [-1/4, 1/4) mod 1, else -1.
    """
def tool_centre_from_led(arm: Arm, joints: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], led: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], led_offset: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
    """
    Tool centre (y, z) [m] of an LED seen at `led` with the arm at `joints`: led - R(tool_angle) led_offset (the inverse of led_position).
    """
def tool_point_position(arm: Arm, joints: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], tool_offset: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
    """
    Position (y, z) [m] of a point at tool_offset (y, z) in the tool frame (the LED): forward(joints) + R(tool_angle) tool_offset.
    """
def validate_controller_options(options: ControllerOptions) -> None:
    """
    Raises ValueError naming the first bad field.
    """
def validate_online_estimator_options(options: OnlineEstimatorOptions) -> None:
    """
    Throws ValueError naming a bad field.
    """
def validate_recovery_options(options: RecoveryOptions) -> None:
    ...
def wire_joint_rates(options: ControllerOptions, joint_positions: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], arm_rates: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(2)"]) -> numpy.typing.NDArray[numpy.float64]:
    """
    Wire-order joint rates (device directions) that turn the arm's two kinematic joints at arm_rates [rad/s]: the Controller's own step 7 (linear x axis keeping the plane, max_rate scaling, signs).
    """
PSD_LOW_INTENSITY: int = 1
PSD_NO_POSITION: int = 4
PSD_SATURATED: int = 2
__version__: str = '0.1.0'
cubic_term_count: int = 10
max_joints: int = 3
StopReason = FollowerStop
