<!-- telesar: 7-DOF anthropomorphic slave arm (right arm), human layout.
     Every number is explained in README.md beside this file.
     Frames: world x forward, y left, z up. At q = 0 the arm hangs straight down. -->
<mujoco model="telesar_arm">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast"/>

  <default>
    <default class="arm">
      <geom type="capsule" contype="1" conaffinity="0" density="0" group="2" rgba="0.75 0.77 0.80 1"/>
      <site group="4" rgba="1 0.3 0.1 1" size="0.008"/>
      <default class="shoulder">
        <joint armature="0.05" damping="0.5" frictionloss="1.0"/>
      </default>
      <default class="upper_arm_rotation">
        <joint armature="0.03" damping="0.3" frictionloss="1.0"/>
      </default>
      <default class="elbow">
        <joint armature="0.03" damping="0.3" frictionloss="0.5"/>
      </default>
      <default class="wrist">
        <joint armature="0.005" damping="0.05" frictionloss="0.2"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- Shoulder mount on the torso; the base is fixed. -->
    <body name="base" pos="0 -0.2 1.4" childclass="arm">
      <geom type="box" size="0.05 0.05 0.05" rgba="0.3 0.3 0.35 1"/>
      <body name="shoulder_pitch_link">
        <joint name="shoulder_pitch" class="shoulder" axis="0 -1 0" range="-1.0472 3.1416"/>
        <inertial pos="0 0 0" mass="0.6" diaginertia="0.0008 0.0008 0.0008"/>
        <geom type="cylinder" fromto="0 0.04 0 0 -0.04 0" size="0.045"/>
        <body name="shoulder_roll_link">
          <joint name="shoulder_roll" class="shoulder" axis="-1 0 0" range="-0.5236 3.1416"/>
          <inertial pos="0 0 -0.03" mass="0.6" diaginertia="0.0009 0.0009 0.0006"/>
          <geom type="cylinder" fromto="0.04 0 0 -0.04 0 0" size="0.04"/>
          <body name="upper_arm">
            <joint name="shoulder_yaw" class="upper_arm_rotation" axis="0 0 1" range="-1.5708 1.2217"/>
            <inertial pos="0 0 -0.1732" mass="1.98" diaginertia="0.01303 0.01462 0.00449"/>
            <geom fromto="0 0 -0.03 0 0 -0.27" size="0.045"/>
            <site name="elbow" pos="0 0 -0.30"/>
            <body name="forearm" pos="0 0 -0.30">
              <joint name="elbow" class="elbow" axis="0 -1 0" range="0 2.5307"/>
              <inertial pos="0 0 -0.1189" mass="1.18" diaginertia="0.00570 0.00618 0.00119"/>
              <geom type="cylinder" fromto="0 0.035 0 0 -0.035 0" size="0.045"/>
              <geom fromto="0 0 -0.03 0 0 -0.23" size="0.038"/>
              <site name="wrist" pos="0 0 -0.26"/>
              <body name="wrist_roll_link" pos="0 0 -0.26">
                <joint name="wrist_roll" class="wrist" axis="0 0 1" range="-1.3963 1.4835"/>
                <inertial pos="0 0 0.01" mass="0.2" diaginertia="0.0001 0.0001 0.0001"/>
                <geom type="sphere" size="0.03"/>
                <body name="wrist_pitch_link">
                  <joint name="wrist_pitch" class="wrist" axis="0 -1 0" range="-1.2217 1.3963"/>
                  <inertial pos="0 0 0" mass="0.15" diaginertia="0.00005 0.00005 0.00005"/>
                  <body name="wrist_yaw_link">
                    <joint name="wrist_yaw" class="wrist" axis="-1 0 0" range="-0.3491 0.6109"/>
                    <inertial pos="0 0 -0.015" mass="0.1" diaginertia="0.00003 0.00003 0.00003"/>
                    <geom type="cylinder" fromto="0 0 0 0 0 -0.03" size="0.03" rgba="0.2 0.2 0.2 1"/>
                    <!-- The hand, welded to the wrist flange through the F/T sensor. -->
                    <body name="hand" pos="0 0 -0.03">
                      <site name="ft_sensor" type="cylinder" size="0.032 0.005"/>
                      <inertial pos="0 0 -0.04" mass="0.45" diaginertia="0.00088 0.00132 0.00054"/>
                      <geom type="box" pos="0 0 -0.04" size="0.015 0.04 0.045" rgba="0.85 0.70 0.60 1"/>
                      <site name="tool" pos="0 0 -0.07"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- Torque-controlled motors [N m] at the joint (gear 1). -->
  <!-- The redundant joint: PD-controlled by the paper's method, driven by the elbow sensor. -->
  <custom>
    <text name="telesar_redundant_joint" data="shoulder_yaw"/>
  </custom>

  <actuator>
    <motor name="shoulder_pitch" joint="shoulder_pitch" ctrlrange="-40 40"/>
    <motor name="shoulder_roll" joint="shoulder_roll" ctrlrange="-40 40"/>
    <motor name="shoulder_yaw" joint="shoulder_yaw" ctrlrange="-20 20"/>
    <motor name="elbow" joint="elbow" ctrlrange="-20 20"/>
    <motor name="wrist_roll" joint="wrist_roll" ctrlrange="-4 4"/>
    <motor name="wrist_pitch" joint="wrist_pitch" ctrlrange="-4 4"/>
    <motor name="wrist_yaw" joint="wrist_yaw" ctrlrange="-4 4"/>
  </actuator>

  <!-- Named postures [rad]: "hanging" (the basic posture) and "fig4" (the paper's Fig. 4:
       arm hanging, elbow bent 90 deg, forearm forward). -->
  <keyframe>
    <key name="hanging" qpos="0 0 0 0 0 0 0"/>
    <key name="fig4" qpos="0 0 0 1.5707963267948966 0 0 0"/>
  </keyframe>

  <sensor>
    <jointpos name="shoulder_pitch_pos" joint="shoulder_pitch"/>
    <jointpos name="shoulder_roll_pos" joint="shoulder_roll"/>
    <jointpos name="shoulder_yaw_pos" joint="shoulder_yaw"/>
    <jointpos name="elbow_pos" joint="elbow"/>
    <jointpos name="wrist_roll_pos" joint="wrist_roll"/>
    <jointpos name="wrist_pitch_pos" joint="wrist_pitch"/>
    <jointpos name="wrist_yaw_pos" joint="wrist_yaw"/>
    <!-- 6-axis F/T sensor between the wrist flange and the hand, in the site frame. -->
    <force name="wrist_force" site="ft_sensor"/>
    <torque name="wrist_torque" site="ft_sensor"/>
  </sensor>
</mujoco>
