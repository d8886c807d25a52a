"""Real-format robot descriptions for the trust-gate tests, written as their vendors ship them.

IRB2400_NO_INERTIAL: a 6-axis arm in the style of ROS-Industrial's abb_irb2400_support
(`irb2400.urdf`, xacro-free): links with visuals only, no <inertial>, base_link -> link_1..6
-> tool0 by a fixed joint. Z1_NAME_CLASH: a 2-joint arm whose gripper joint and link share
the name `gripperStator`, as Unitree's z1_description does.
"""

from __future__ import annotations

_IRB_JOINTS = (  # name, parent, child, origin xyz, axis, lower, upper  [m], [rad]
    ("joint_1", "base_link", "link_1", "0 0 0", "0 0 1", -3.1416, 3.1416),
    ("joint_2", "link_1", "link_2", "0.1 0 0.615", "0 1 0", -1.7453, 1.9199),
    ("joint_3", "link_2", "link_3", "0 0 0.705", "0 1 0", -1.0472, 1.1345),
    ("joint_4", "link_3", "link_4", "0 0 0.135", "1 0 0", -3.4907, 3.4907),
    ("joint_5", "link_4", "link_5", "0.755 0 0", "0 1 0", -2.0944, 2.0944),
    ("joint_6", "link_5", "link_6", "0.085 0 0", "1 0 0", -6.9813, 6.9813),
)

IRB2400_JOINTS = tuple(j[0] for j in _IRB_JOINTS)


def _irb_link(name: str) -> str:
    return f"""  <link name="{name}">
    <visual><geometry><mesh filename="package://abb_irb2400_support/meshes/irb2400/visual/{name}.stl"/>
    </geometry><material name="yellow"><color rgba="0.96 0.76 0.13 1"/></material></visual>
    <collision><geometry><mesh filename="package://abb_irb2400_support/meshes/irb2400/collision/{name}.stl"/>
    </geometry></collision>
  </link>
"""


def irb2400_urdf() -> str:
    """The IRB 2400-like URDF without any <inertial>."""
    parts = ['<?xml version="1.0" ?>\n<robot name="abb_irb2400">\n']
    parts += [_irb_link(n) for n in ("base_link", "link_1", "link_2", "link_3", "link_4", "link_5", "link_6")]
    parts.append('  <link name="tool0"/>\n')
    for name, parent, child, xyz, axis, lo, hi in _IRB_JOINTS:
        parts.append(
            f"""  <joint name="{name}" type="revolute">
    <origin xyz="{xyz}" rpy="0 0 0"/><parent link="{parent}"/><child link="{child}"/>
    <axis xyz="{axis}"/><limit lower="{lo}" upper="{hi}" effort="0" velocity="2.618"/>
  </joint>
"""
        )
    parts.append(
        """  <joint name="joint_6-tool0" type="fixed">
    <parent link="link_6"/><child link="tool0"/><origin xyz="0 0 0" rpy="0 1.5708 0"/>
  </joint>
</robot>
"""
    )
    return "".join(parts)


def _inertial(mass: float, x: float) -> str:
    return (
        f'<inertial><origin xyz="{x} 0 0"/><mass value="{mass}"/>'
        '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>'
    )


def z1_name_clash_urdf() -> str:
    """Joint `gripperStator` (fixed) and link `gripperStator` share a name; two moving joints."""
    return f"""<?xml version="1.0" ?>
<robot name="z1_like">
  <link name="link00"/>
  <link name="link01">{_inertial(0.67, 0.0)}</link>
  <link name="link02">{_inertial(1.2, 0.15)}</link>
  <link name="gripperStator">{_inertial(0.5, 0.05)}</link>
  <joint name="joint1" type="revolute">
    <origin xyz="0 0 0.0585"/><parent link="link00"/><child link="link01"/><axis xyz="0 0 1"/>
    <limit lower="-2.6179" upper="2.6179" effort="30" velocity="10"/>
  </joint>
  <joint name="joint2" type="revolute">
    <origin xyz="0 0 0.045"/><parent link="link01"/><child link="link02"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="2.9670" effort="60" velocity="10"/>
  </joint>
  <joint name="gripperStator" type="fixed">
    <origin xyz="0.35 0 0"/><parent link="link02"/><child link="gripperStator"/>
  </joint>
</robot>
"""
