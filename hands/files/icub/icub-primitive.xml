<!-- The iCub mk2 right hand from primitives (capsules and a box), on the published link
     offsets, joint axes and ranges of the iCub hand (docs/hands.md); the workbench's own model,
     under the workbench's licence. Frame: fingers along -x, palm facing -y; every joint turns
     about its link's local z. The 20 physical joints carry the iCub's names (thumb_0 ... little_3;
     middle_0 is fixed, a body without a joint); the equalities are the couplingICubHandMk2 law
     and the 9 position actuators, named after the iCub's axes, drive each axis' leader joint. -->
<mujoco model="icub_hand">
  <compiler angle="degree" autolimits="true"/>
  <asset>
    <material name="hand" rgba="0.84 0.84 0.86 1"/>
    <material name="palm" rgba="0.72 0.72 0.75 1"/>
  </asset>
  <default>
    <joint damping="0.05" armature="0.0002" frictionloss="0.01"/>
    <geom material="hand" solref="0.005 1" solimp="0.5 0.99 0.0001" friction="1 0.005 0.0001" contype="1" conaffinity="0"/>
  </default>
  <worldbody>
    <body name="palm" pos="0.02 0 0.08">
      <geom name="palm" type="box" size="0.0394 0.0335 0.0149" pos="-0.0257 0.0063 0.0067" quat="0.7011 -0.7011 0.0923 0.0923" material="palm"/>
      <body name="thumb_0" pos="-0.03185 -0.00406 0.0192" quat="0.0383 0.6149 -0.0162 0.7875">
        <joint name="thumb_0" axis="0 0 1" range="0 90"/>
        <geom type="capsule" fromto="0 0 0 0.021 0 0" size="0.0065"/>
        <body name="thumb_1" pos="0.0211 0.0049 0" quat="0.7071 -0.7071 0 0">
          <joint name="thumb_1" axis="0 0 1" range="0 90"/>
          <geom type="capsule" fromto="0 0 0 0.026 0 0" size="0.0065"/>
          <body name="thumb_2" pos="0.026 0 0" quat="1 0 0 0">
            <joint name="thumb_2" axis="0 0 1" range="0 90"/>
            <geom type="capsule" fromto="0 0 0 0.022 0 0" size="0.006"/>
            <body name="thumb_3" pos="0.022 0 0" quat="1 0 0 0">
              <joint name="thumb_3" axis="0 0 1" range="0 90"/>
              <geom type="capsule" fromto="0 0 0 0.018 0 0" size="0.0065"/>
            </body>
          </body>
        </body>
      </body>
      <body name="index_0" pos="-0.05256 0.00514 0.03947" quat="0.1201 0.1143 -0.7273 0.6659">
        <joint name="index_0" axis="0 0 1" range="-20 0"/>
        <geom type="capsule" fromto="0 0 0 0.015 0 0" size="0.006"/>
        <body name="index_1" pos="0.0148 0.00175 0" quat="0.7071 0.7071 0 0">
          <joint name="index_1" axis="0 0 1" range="0 90"/>
          <geom type="capsule" fromto="0 0 0 0.026 0 0" size="0.0065"/>
          <body name="index_2" pos="0.0259 0 0" quat="1 0 0 0">
            <joint name="index_2" axis="0 0 1" range="0 90"/>
            <geom type="capsule" fromto="0 0 0 0.022 0 0" size="0.006"/>
            <body name="index_3" pos="0.022 0 0" quat="1 0 0 0">
              <joint name="index_3" axis="0 0 1" range="0 90"/>
              <geom type="capsule" fromto="0 0 0 0.018 0 0" size="0.0065"/>
            </body>
          </body>
        </body>
      </body>
      <body name="middle_0" pos="-0.05754 0.00604 0.02378" quat="0.0923 0.0923 -0.7011 0.7011">
        <geom type="capsule" fromto="0 0 0 0.015 0 0" size="0.006"/>
        <body name="middle_1" pos="0.0153 0.0022 0" quat="0.7071 0.7071 0 0">
          <joint name="middle_1" axis="0 0 1" range="0 90"/>
          <geom type="capsule" fromto="0 0 0 0.026 0 0" size="0.0065"/>
          <body name="middle_2" pos="0.0258 0 0" quat="1 0 0 0">
            <joint name="middle_2" axis="0 0 1" range="0 90"/>
            <geom type="capsule" fromto="0 0 0 0.024 0 0" size="0.006"/>
            <body name="middle_3" pos="0.024 0 0" quat="1 0 0 0">
              <joint name="middle_3" axis="0 0 1" range="0 90"/>
              <geom type="capsule" fromto="0 0 0 0.018 0 0" size="0.0065"/>
            </body>
          </body>
        </body>
      </body>
      <body name="ring_0" pos="-0.06069 0.00544 0.00866" quat="0.0851 0.0245 -0.6987 0.71">
        <joint name="ring_0" axis="0 0 1" range="0 20"/>
        <geom type="capsule" fromto="0 0 0 0.015 0 0" size="0.006"/>
        <body name="ring_1" pos="0.0148 0.00175 0" quat="0.7071 0.7071 0 0">
          <joint name="ring_1" axis="0 0 1" range="0 90"/>
          <geom type="capsule" fromto="0 0 0 0.026 0 0" size="0.0065"/>
          <body name="ring_2" pos="0.0259 0 0" quat="1 0 0 0">
            <joint name="ring_2" axis="0 0 1" range="0 90"/>
            <geom type="capsule" fromto="0 0 0 0.022 0 0" size="0.006"/>
            <body name="ring_3" pos="0.022 0 0" quat="1 0 0 0">
              <joint name="ring_3" axis="0 0 1" range="0 90"/>
              <geom type="capsule" fromto="0 0 0 0.018 0 0" size="0.0065"/>
            </body>
          </body>
        </body>
      </body>
      <body name="little_0" pos="-0.06363 0.00444 -0.01011" quat="0.0851 0.0245 -0.6987 0.71">
        <joint name="little_0" axis="0 0 1" range="0 20"/>
        <geom type="capsule" fromto="0 0 0 0.015 0 0" size="0.006"/>
        <body name="little_1" pos="0.0148 -0.00175 0" quat="0.7071 0.7071 0 0">
          <joint name="little_1" axis="0 0 1" range="0 90"/>
          <geom type="capsule" fromto="0 0 0 0.022 0 0" size="0.0065"/>
          <body name="little_2" pos="0.0219 0 0" quat="1 0 0 0">
            <joint name="little_2" axis="0 0 1" range="0 90"/>
            <geom type="capsule" fromto="0 0 0 0.019 0 0" size="0.006"/>
            <body name="little_3" pos="0.019 0 0" quat="1 0 0 0">
              <joint name="little_3" axis="0 0 1" range="0 90"/>
              <geom type="capsule" fromto="0 0 0 0.018 0 0" size="0.0065"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <joint joint1="thumb_3" joint2="thumb_2" polycoef="0 1 0 0 0"/>
    <joint joint1="index_3" joint2="index_2" polycoef="0 1 0 0 0"/>
    <joint joint1="middle_3" joint2="middle_2" polycoef="0 1 0 0 0"/>
    <joint joint1="ring_0" joint2="index_0" polycoef="0 -1 0 0 0"/>
    <joint joint1="little_0" joint2="ring_0" polycoef="0 1 0 0 0"/>
    <joint joint1="ring_2" joint2="ring_1" polycoef="0 1 0 0 0"/>
    <joint joint1="ring_3" joint2="ring_1" polycoef="0 1 0 0 0"/>
    <joint joint1="little_1" joint2="ring_1" polycoef="0 1 0 0 0"/>
    <joint joint1="little_2" joint2="ring_1" polycoef="0 1 0 0 0"/>
    <joint joint1="little_3" joint2="ring_1" polycoef="0 1 0 0 0"/>
  </equality>
  <actuator>
    <position name="hand_finger" joint="index_0" kp="0.5" forcerange="-2 2"/>
    <position name="thumb_oppose" joint="thumb_0" kp="0.5" forcerange="-2 2"/>
    <position name="thumb_proximal" joint="thumb_1" kp="0.5" forcerange="-2 2"/>
    <position name="thumb_distal" joint="thumb_2" kp="0.5" forcerange="-2 2"/>
    <position name="index_proximal" joint="index_1" kp="0.5" forcerange="-2 2"/>
    <position name="index_distal" joint="index_2" kp="0.5" forcerange="-2 2"/>
    <position name="middle_proximal" joint="middle_1" kp="0.5" forcerange="-2 2"/>
    <position name="middle_distal" joint="middle_2" kp="0.5" forcerange="-2 2"/>
    <position name="pinky" joint="ring_1" kp="0.5" forcerange="-2 2"/>
  </actuator>
</mujoco>
