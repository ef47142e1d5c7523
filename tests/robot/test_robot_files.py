"""A robot description read from files is checked like any other input: a bad URDF or parameter
file gives a ValueError naming the file, the field and the value, never a library's exception or
a model that loads with a wrong number."""

import re

import pytest
from hypothesis import given, settings, strategies as st

from aerialswing import robot
from aerialswing.robot.model import HYDRUS_DIR


def write_variant(tmp_path, toml_edit=None, urdf_edit=None):
    """Copies of the shipped hydrus.urdf / hydrus.toml, each passed through an edit."""
    urdf = (HYDRUS_DIR / "hydrus.urdf").read_text()
    toml = (HYDRUS_DIR / "hydrus.toml").read_text()
    (tmp_path / "hydrus.urdf").write_text(urdf_edit(urdf) if urdf_edit else urdf)
    (tmp_path / "hydrus.toml").write_text(toml_edit(toml) if toml_edit else toml)
    return tmp_path / "hydrus.urdf", tmp_path / "hydrus.toml"


def test_params_file_not_utf8_names_the_file(tmp_path):
    u, t = write_variant(tmp_path)
    t.write_bytes(t.read_bytes() + "# caf\xe9\n".encode("latin-1"))
    with pytest.raises(ValueError, match=r"params_path: .*hydrus\.toml.* is not valid TOML"):
        robot.load(u, t)


@pytest.mark.parametrize("table", ["model", "racket", "contact"])
def test_params_optional_table_given_as_a_value(tmp_path, table):
    def edit(text):   # `table = 5` at the top, the real table renamed out of the way
        return f"{table} = 5\n" + re.sub(rf"^\[{table}\]", f"[unused_{table}]", text, flags=re.M)
    u, t = write_variant(tmp_path, toml_edit=edit)
    with pytest.raises(ValueError, match=rf"hydrus\.toml.*\[{table}\] must be a table, got 5"):
        robot.load(u, t)


def test_params_joint_table_given_as_a_value(tmp_path):
    u, t = write_variant(tmp_path, toml_edit=lambda s: s.replace("[joints.joint1]\n", "[joints]\njoint1 = 5\n[unused]\n"))
    with pytest.raises(ValueError, match=r"hydrus\.toml.*\[joints\.joint1\]: must be a table, got 5"):
        robot.load(u, t)


@pytest.mark.parametrize("value", ["0", "1.5", "[1, 2]"])
def test_params_racket_link_not_a_name(tmp_path, value):
    u, t = write_variant(tmp_path, toml_edit=lambda s: s.replace('link = "racket"', f"link = {value}"))
    with pytest.raises(ValueError, match=r"hydrus\.toml.*\[racket\]: link must be a link name"):
        robot.load(u, t)


def _rotor2(extra):
    """An edit adding lines to the second [[rotors]] table."""
    return lambda s: s.replace('frame = "rotor2"\n', f'frame = "rotor2"\n{extra}\n')


@pytest.mark.parametrize("extra", ["thrust_min = 15.0\nthrust_max = 5.0", "thrust_min = 0.0\nthrust_max = 0.0",
                                   "thrust_max = 1.0"])
def test_params_per_rotor_thrust_range_empty(tmp_path, extra):
    u, t = write_variant(tmp_path, toml_edit=_rotor2(extra))
    with pytest.raises(ValueError, match=r"hydrus\.toml.*\[\[rotors\]\] #2: thrust_max .* must exceed thrust_min"):
        robot.load(u, t)


def test_params_same_rotor_frame_twice(tmp_path):
    u, t = write_variant(tmp_path, toml_edit=lambda s: s.replace(
        'frame = "rotor4"\nlink = "link4"', 'frame = "rotor3"\nlink = "link3"'))
    with pytest.raises(ValueError, match=r"hydrus\.toml.*\[\[rotors\]\]: frame 'rotor3' is named by more than one"):
        robot.load(u, t)


def test_params_zero_drag_ratio(tmp_path):
    u, t = write_variant(tmp_path, toml_edit=lambda s: s.replace("drag_ratio = 0.0172", "drag_ratio = 0.0"))
    with pytest.raises(ValueError, match=r"hydrus\.toml.*\[rotor\] drag_ratio: expected a positive number, got 0.0"):
        robot.load(u, t)


LINK1_MASS = '<mass value="0.58712"/>'
LINK1_INERTIA = 'ixx="0.00179" iyy="0.01605" izz="0.01714" ixy="0" ixz="0.00067" iyz="0"'


@pytest.mark.parametrize("mass, shown", [('value="nan"', "got nan"), ('value="inf"', "got inf"),
                                         ('value="-0.58712"', "got -0.58712"), ('value="abc"', "got 'abc'"),
                                         ("", "got None")])
def test_urdf_link_mass_not_a_mass(tmp_path, mass, shown):
    # the URDF reader took "nan", "inf", "abc" and a missing value as "no inertial": link1 massless
    u, t = write_variant(tmp_path, urdf_edit=lambda s: s.replace(LINK1_MASS, f"<mass {mass}/>", 1))
    with pytest.raises(ValueError, match=rf"urdf_path .*hydrus\.urdf.* link 'link1' <mass> value: .*{shown}"):
        robot.load(u, t)


@pytest.mark.parametrize("inertia", [
    LINK1_INERTIA.replace('ixx="0.00179"', 'ixx="-0.00179"'),             # a negative moment
    LINK1_INERTIA.replace('ixz="0.00067"', 'ixz="0.5"'),                  # indefinite
    LINK1_INERTIA.replace('izz="0.01714"', 'izz="0.05"'),                 # A + B < C: no rigid body
    'ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"',                    # 0.587 kg with no inertia
])
def test_urdf_link_inertia_not_a_rigid_body(tmp_path, inertia):
    u, t = write_variant(tmp_path, urdf_edit=lambda s: s.replace(LINK1_INERTIA, inertia, 1))
    with pytest.raises(ValueError, match=r"hydrus\.urdf.* link 'link1' <inertia>: not a rigid body's inertia"):
        robot.load(u, t)


def test_urdf_link_inertia_nan(tmp_path):
    u, t = write_variant(tmp_path, urdf_edit=lambda s: s.replace('ixx="0.00179"', 'ixx="nan"', 1))
    with pytest.raises(ValueError, match=r"hydrus\.urdf.* link 'link1' <inertia>: expected finite numbers, got ixx=nan"):
        robot.load(u, t)


def test_urdf_joint_limit_lower_above_upper(tmp_path):
    # the parameter file gives joint1's limits, so only the URDF (what MuJoCo builds) was wrong
    u, t = write_variant(tmp_path, urdf_edit=lambda s: s.replace(
        '<limit lower="-1.570796327"', '<limit lower="2.0"', 1))
    with pytest.raises(ValueError, match=r"hydrus\.urdf.* joint 'joint1' <limit>: lower 2.0 must be below upper"):
        robot.load(u, t)


def test_urdf_not_utf8_names_the_file(tmp_path):
    u, t = write_variant(tmp_path)
    u.write_bytes(u.read_bytes().replace(b"<robot", "<!-- caf\xe9 --><robot".encode("latin-1"), 1))
    with pytest.raises(ValueError, match=r"urdf_path: .*hydrus\.urdf.* is not well-formed XML"):
        robot.load(u, t)


def test_shipped_files_pass_the_checks():
    m = robot.load_hydrus()
    assert m.mass == pytest.approx(4.0246, abs=1e-9)   # every link's inertial counted


@pytest.mark.parametrize("old, new, shown", [
    ("length = 0.68", 'length = "abc"', r"length: expected a number, got 'abc'"),
    ("length = 0.68", "length = -0.68", r"length: expected a positive number, got -0.68"),
    ("length = 0.68\n", "\n", r"missing racket parameter 'length'"),     # the planner's KeyError
    ("head_center = [0.545, 0.0, 0.0]", "head_center = [0.545, 0.0]", r"head_center: expected a list of 3"),
    ("head_center = [0.545, 0.0, 0.0]", "", r"missing racket parameter 'head_center'"),  # the simulator's KeyError
    ("head_radius = 0.135", 'head_radius = "abc"', r"head_radius: expected a number, got 'abc'"),
    ("head_radius = 0.135", "head_radius = nan", r"head_radius: expected a finite number"),
])
def test_params_racket_geometry(tmp_path, old, new, shown):
    u, t = write_variant(tmp_path, toml_edit=lambda s: s.replace(old, new, 1))
    with pytest.raises(ValueError, match=rf"hydrus\.toml.*\[racket\].*{shown}"):
        robot.load(u, t)


@pytest.mark.parametrize("value, shown", [('"abc"', "expected a number, got 'abc'"),
                                          ("0.0", "expected a positive number, got 0.0"),
                                          ("-1.0", "expected a positive number, got -1.0")])
def test_params_servo_time_constant(tmp_path, value, shown):
    # the simulator divided by it: TypeError for a string, an unstable servo for 0 or below
    u, t = write_variant(tmp_path, toml_edit=lambda s: s.replace(
        "servo_time_constant = 0.02", f"servo_time_constant = {value}"))
    with pytest.raises(ValueError, match=rf"hydrus\.toml.*\[joints\.racket_joint\] servo_time_constant: {shown}"):
        robot.load(u, t)


@pytest.mark.parametrize("old, new, key", [
    ("position_max = 1.5707963267948966\n", "position_max = inf\n", "position_max"),
    ("position_max = 1.5707963267948966\n", "position_max = 1e308\n", "position_max"),
    ("position_min = -1.5707963267948966\n", "position_min = -3.0\n", "position_min"),
    ("velocity_max = 0.5            # rad/s", "velocity_max = inf", "velocity_max"),
    ("torque_max = 10.0             # N m", "torque_max = 1e308", "torque_max"),
])
def test_params_joint_limit_disagrees_with_urdf(tmp_path, old, new, key):
    # the planner took the file's range while the simulator's hard limit is the URDF's
    u, t = write_variant(tmp_path, toml_edit=lambda s: s.replace(old, new, 1))
    with pytest.raises(ValueError, match=rf"hydrus\.toml.*\[joints\.joint1\] {key}: .* disagrees with the URDF's <limit>"):
        robot.load(u, t)


def test_joint_limit_overrides_still_rewrite_the_urdf():
    m = robot.load_hydrus(racket_position_max=1.0, joints={"joint1": {"velocity_max": 0.25}})
    assert m.joint_position_max[3] == 1.0 and m.joint_velocity_max[0] == 0.25


def test_params_fewer_than_four_rotors(tmp_path):
    # with rotor4's table gone the model loaded, every hover thrust NaN, and the planner said "ok"
    def drop_rotor4(text):
        head, tail = text.split('[[rotors]]\nframe = "rotor4"')
        return head + tail[tail.index("[joints.joint1]"):]
    u, t = write_variant(tmp_path, toml_edit=drop_rotor4)
    with pytest.raises(ValueError, match=r"hydrus\.toml.*: 3 \[\[rotors\]\] tables: a multirotor needs at least 4"):
        robot.load(u, t)


@pytest.mark.parametrize("line, shown", [
    ('allocation_length = "abc"', r"\[model\] allocation_length: expected a number, got 'abc'"),
    ("allocation_length = [0.3]", r"\[model\] allocation_length: expected a number, got \[0.3\]"),
    ('singular_tolerance = "abc"', r"\[model\] singular_tolerance: expected a number, got 'abc'"),
    ("singular_tolerance = nan", r"\[model\] singular_tolerance: expected a finite number, got nan"),
    ("singular_tolerance = 1.0", r"\[model\] singular_tolerance: expected a number below 1, got 1.0"),
    ("imu_link = 5", r"\[model\] imu_link: expected a name, got 5"),
    ('imu_link = "nope"', r"\[model\] imu_link: no link 'nope' in the URDF"),
    ("gravity = 1" + "0" * 400, r"\[model\] gravity: expected a finite number, got an integer of 401 digits"),
])
def test_params_model_options(tmp_path, line, shown):
    key = line.split(" =")[0]
    def edit(text):   # the line replaces the key's own line, or joins [model]
        lines = [x for x in text.splitlines() if not x.startswith(key + " ")]
        return "\n".join(lines).replace("[model]\n", f"[model]\n{line}\n", 1)
    u, t = write_variant(tmp_path, toml_edit=edit)
    with pytest.raises(ValueError, match=rf"hydrus\.toml.*{shown}"):
        robot.load(u, t)


def test_params_joint_limit_integer_too_large(tmp_path):
    u, t = write_variant(tmp_path, toml_edit=lambda s: s.replace(
        "torque_max = 10.0             # N m", "torque_max = 1" + "0" * 400, 1))
    with pytest.raises(ValueError, match=r"hydrus\.toml.*\[joints\.joint1\]: torque_max: expected a number, got an integer of 401"):
        robot.load(u, t)


LINK1_COM = '<origin xyz="0.357 0 0.018" rpy="0 0 0"/>'


@pytest.mark.parametrize("origin, attr", [('xyz="nan 0 0.018" rpy="0 0 0"', "xyz"), ('xyz="inf 0 0.018" rpy="0 0 0"', "xyz"),
                                          ('xyz="0.357 0" rpy="0 0 0"', "xyz"), ('xyz="a b c" rpy="0 0 0"', "xyz"),
                                          ('xyz="0.357 0 0.018" rpy="nan 0 0"', "rpy")])
def test_urdf_inertial_origin_unreadable(tmp_path, origin, attr):
    # the URDF reader dropped such an inertial: link1 was massless, 3.437 kg instead of 4.025
    u, t = write_variant(tmp_path, urdf_edit=lambda s: s.replace(LINK1_COM, f"<origin {origin}/>", 1))
    with pytest.raises(ValueError, match=rf"hydrus\.urdf.* link 'link1' <inertial> <origin> {attr}: expected three finite"):
        robot.load(u, t)


def test_urdf_joint_axis_zero(tmp_path):
    # loaded with every hover thrust NaN
    u, t = write_variant(tmp_path, urdf_edit=lambda s: s.replace(
        '<origin xyz="0.6 0 0" rpy="0 0 0"/>\n    <axis xyz="0 0 1"/>',
        '<origin xyz="0.6 0 0" rpy="0 0 0"/>\n    <axis xyz="0 0 0"/>', 1))
    with pytest.raises(ValueError, match=r"hydrus\.urdf.* joint 'joint1' <axis> xyz: must not be zero, got '0 0 0'"):
        robot.load(u, t)


@pytest.mark.parametrize("old, new, shown", [
    ('link = "racket"  ', 'link = "link4"  ', r"'link4' is carried by joint 'joint3', not by the racket joint 'racket_joint'"),
    ('joint = "racket_joint"', 'joint = "joint3"', r"'racket' is carried by joint 'racket_joint', not by the racket joint 'joint3'"),
])
def test_params_racket_link_not_moved_by_the_racket_joint(tmp_path, old, new, shown):
    # loaded; the planner then refused with a misleading "no collision-free racket angle"
    u, t = write_variant(tmp_path, toml_edit=lambda s: s.replace(old, new, 1))
    with pytest.raises(ValueError, match=rf"hydrus\.toml.*\[racket\] link: {shown}"):
        robot.load(u, t)


@pytest.mark.parametrize("edit, shown", [
    (("thrust_min = 1.0 ", "thrust_maxx = 25.0\nthrust_min = 1.0 "),
     r"\[rotor\]: unknown key 'thrust_maxx' \(known: thrust_min, thrust_max, drag_ratio, "
     r"motor_time_constant\); did you mean 'thrust_max'\?"),
    (("gravity = 9.80665", "gravity = 9.80665\ngravty = 1.62"), r"\[model\]: unknown key 'gravty' .*'gravity'\?"),
    (('frame = "rotor2"\n', 'frame = "rotor2"\nspinn = 1\n'), r"\[\[rotors\]\] #2: unknown key 'spinn'"),
    (("velocity_max = 8.0", "velocity_max = 8.0\nvelocity_maxx = 1.0"),
     r"\[joints\.racket_joint\]: unknown key 'velocity_maxx' \(known: position_min, .*servo_time_constant\)"),
    (("length = 0.68", "length = 0.68\nlenght = 0.5"), r"\[racket\]: unknown key 'lenght'"),
    (("voltage = 25.2 ", "voltag = 22.2\nvoltage = 25.2 "), r"\[battery\]: unknown key 'voltag'"),
    (("fc_t_min = 0.01", "fc_t_min = 0.01\nfc_x_min = 1.0"), r"\[flyable\]: unknown key 'fc_x_min'"),
    (("exclude = []", "exclude = []\nexclude_pairs = []"), r"\[contact\]: unknown key 'exclude_pairs'"),
    (("[rotor]  ", "[rotorr]\nthrust_max = 5.0\n\n[rotor]  "),
     r": unknown top-level table or key 'rotorr' \(known: model, rotor, battery, .*\); did you mean 'rotor'\?"),
])
def test_params_unknown_key_is_named_with_the_known_ones(tmp_path, edit, shown):
    # each loaded without a word: a misspelt key left the default (or the file's other value) in place
    u, t = write_variant(tmp_path, toml_edit=lambda s: s.replace(*edit, 1))
    assert t.read_text() != (HYDRUS_DIR / "hydrus.toml").read_text()
    with pytest.raises(ValueError, match=rf"hydrus\.toml.*{shown}"):
        robot.load(u, t)


@pytest.mark.parametrize("entry", ['[["link1", "link3"]]', '["link1"]'])
def test_params_contact_exclude_must_be_empty(tmp_path, entry):
    """The simulator's robot geoms never collide with each other, so there is no contact to
    exclude: a non-empty list was read and silently ignored; it is refused."""
    u, t = write_variant(tmp_path, toml_edit=lambda s: s.replace("exclude = []", f"exclude = {entry}", 1))
    with pytest.raises(ValueError, match=r"hydrus\.toml.*\[contact\] exclude: must be empty"):
        robot.load(u, t)


@pytest.mark.parametrize("edit, shown", [
    (("gravity = 9.80665", "gravity = 1e20"), r"\[model\] gravity: must be in \[0\.1, 100\] m/s\^2 \(.*\), got 1e\+20"),
    (("gravity = 9.80665", "gravity = 980.665"), r"\[model\] gravity: must be in .*, got 980\.665"),
    (("gravity = 9.80665", "gravity = 0.00980665"), r"\[model\] gravity: must be in .*, got 0\.00980665"),
    (('frame = "rotor2"\n', 'frame = "rotor2"\nthrust_max = 2000.0\n'), r"\[\[rotors\]\] #2 thrust_max: must be in \[0, 1000\] N .*, got 2000\.0"),
    (("drag_ratio = 0.0172", "drag_ratio = 17.2"), r"\[rotor\] drag_ratio: must be in \[0, 1\] m .*, got 17\.2"),
    (("motor_time_constant = 0.01", "motor_time_constant = 10.0"), r"\[rotor\] motor_time_constant: must be in \[0, 1\] s .*, got 10\.0"),
    (("servo_time_constant = 0.02", "servo_time_constant = 20.0"), r"servo_time_constant: must be in \[0, 1\] s .*, got 20\.0"),
    (("length = 0.68", "length = 680.0"), r"\[racket\] length: must be in \[0, 10\] m \(.*\), got 680\.0"),
    (("head_center = [0.545, 0.0, 0.0]", "head_center = [545.0, 0.0, 0.0]"), r"\[racket\] head_center\[0\]: must be in \[-10, 10\] m .*, got 545\.0"),
    (("position = [0.3, 0.0, 0.013]", "position = [0.3, 0.0, -13.0]"), r"\[\[rotors\]\] #1 position\[2\]: must be in \[-10, 10\] m .*, got -13\.0"),
    (("[22.2, 23.2, 24.2, 25.2]", "[22.2, 23.2, 24.2, 25200.0]"), r"\[battery\] table_voltage\[3\]: must be in \[0, 1000\] V .*, got 25200\.0"),
    (("[16.8, 18.0, 19.0, 20.0]", "[16.8, 18.0, 19.0, 1e30]"), r"\[battery\] table_thrust_max\[3\]: must be in \[0, 1000\] N .*, got 1e\+30"),
])
def test_params_absurd_physical_value_is_refused(tmp_path, edit, shown):
    # each finite and of the right sign, and each loaded: a robot on no planet, a 680 m racket
    u, t = write_variant(tmp_path, toml_edit=lambda s: s.replace(*edit, 1))
    assert t.read_text() != (HYDRUS_DIR / "hydrus.toml").read_text()
    with pytest.raises(ValueError, match=rf"hydrus\.toml.*{shown}"):
        robot.load(u, t)


@pytest.mark.parametrize("old, new, shown", [
    (LINK1_MASS, '<mass value="1e30"/>', r"link 'link1' <mass> value: must be in \[0, 100\] kg \(.*\), got 1e\+30"),
    (LINK1_MASS, '<mass value="587.12"/>', r"link 'link1' <mass> value: must be in .*, got 587\.12"),
    (LINK1_INERTIA, 'ixx="1790" iyy="16050" izz="17140" ixy="0" ixz="670" iyz="0"',
     r"link 'link1' <inertia> largest principal moment: must be in \[0, 2500\] kg m\^2 .*, got 171\d\d\.\d*"),
])
def test_urdf_absurd_mass_or_inertia_is_refused(tmp_path, old, new, shown):
    u, t = write_variant(tmp_path, urdf_edit=lambda s: s.replace(old, new, 1))
    with pytest.raises(ValueError, match=rf"hydrus\.urdf.*{shown}"):
        robot.load(u, t)


def test_an_absurd_override_names_the_field():
    with pytest.raises(ValueError, match=r"\[model\] gravity: must be in \[0\.1, 100\] m/s\^2 .*, got 1e\+20"):
        robot.load_hydrus(gravity=1e20)
    with pytest.raises(ValueError, match=r"\[rotor\] thrust_max: must be in \[0, 1000\] N .*, got 1e\+30"):
        robot.load_hydrus(thrust_max=1e30)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.floats(-3.0, 4.0), st.sampled_from(["gravity", "thrust_max", "drag_ratio", "motor_time_constant"]))
def test_a_plausible_value_loads_and_an_implausible_one_is_refused(exponent, field):
    """10**exponent in the field: accepted exactly inside the documented range (the range's
    own bounds from params_schema.RANGES), refused outside naming the field; the thrust range
    stays non-empty (thrust_min 1.0 is below every tried thrust_max but the smallest)."""
    from aerialswing.robot import params as P
    from aerialswing.robot.params_schema import RANGES

    raw = P.read_params(HYDRUS_DIR / "hydrus.toml")
    raw.pop("battery")                                      # its table would set thrust_max
    value = 10.0 ** exponent
    section, kind = {"gravity": ("model", "gravity"), "thrust_max": ("rotor", "thrust"),
                     "drag_ratio": ("rotor", "drag_ratio"),
                     "motor_time_constant": ("rotor", "time_constant")}[field]
    raw[section][field] = value
    if field == "thrust_max":
        raw["rotor"]["thrust_min"] = 0.0
    low, high = RANGES[kind][:2]
    joints = ["joint1", "joint2", "joint3", "racket_joint"]
    limits = P.urdf_joint_limits(HYDRUS_DIR / "hydrus.urdf")
    if low <= value <= high:
        assert P.validate(raw, joints, limits)[section][field] == value
    else:
        with pytest.raises(ValueError, match=rf"\[{section}\] {field}: must be in .*, got "):
            P.validate(raw, joints, limits)
