<!-- telesar: the operator's right arm (a human), kinematics for the master-slave experiments.
     Frame: the operator's torso, origin at the shoulder, x forward, y left, z up; q = 0 hangs down.
     Numbers and sources: README.md beside this file. -->
<mujoco model="operator_arm">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <geom type="capsule" contype="0" conaffinity="0" density="0" rgba="0.85 0.70 0.60 1"/>
    <site size="0.008" rgba="0.1 0.6 1 1"/>
  </default>
  <worldbody>
    <body name="shoulder">
      <joint name="shoulder_pitch" axis="0 -1 0" range="-1.0472 3.1416"/>
      <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/>
      <body name="shoulder_roll_link">
        <joint name="shoulder_roll" axis="-1 0 0" range="-0.5236 3.1416"/>
        <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/>
        <body name="upper_arm">
          <joint name="shoulder_yaw" axis="0 0 1" range="-1.5708 1.2217"/>
          <inertial pos="0 0 -0.1674" mass="1.98" diaginertia="0.01216 0.01365 0.00419"/>
          <geom fromto="0 0 0 0 0 -0.29" size="0.045"/>
          <!-- The elbow sensor: a 3-axis accelerometer strapped on the lateral side, near the elbow. -->
          <site name="elbow_sensor" pos="0 -0.045 -0.25" type="box" size="0.012 0.004 0.012"/>
          <site name="elbow" pos="0 0 -0.29"/>
          <body name="forearm" pos="0 0 -0.29">
            <joint name="elbow" axis="0 -1 0" range="0 2.5307"/>
            <inertial pos="0 0 -0.1166" mass="1.18" diaginertia="0.00544 0.00590 0.00114"/>
            <geom fromto="0 0 0 0 0 -0.255" size="0.035"/>
            <site name="wrist" pos="0 0 -0.255"/>
            <body name="hand_roll" pos="0 0 -0.255">
              <joint name="wrist_roll" axis="0 0 1" range="-1.3963 1.4835"/>
              <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/>
              <body name="hand_pitch">
                <joint name="wrist_pitch" axis="0 -1 0" range="-1.2217 1.3963"/>
                <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/>
                <body name="hand">
                  <joint name="wrist_yaw" axis="-1 0 0" range="-0.3491 0.6109"/>
                  <inertial pos="0 0 -0.05" mass="0.45" diaginertia="0.00088 0.00132 0.00054"/>
                  <geom type="box" pos="0 0 -0.045" size="0.012 0.04 0.045"/>
                  <!-- Where the hand holds the master's grip. -->
                  <site name="tool" pos="0 0 -0.085"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <keyframe>
    <key name="fig4" qpos="0 0 0 1.5707963267948966 0 0 0"/>
  </keyframe>
</mujoco>
