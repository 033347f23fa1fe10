<!--
  COMAN (IIT COmpliant huMANoid), 23-DoF primitive-geometry MJCF.

  Kinematics, limits and inertials: iit-coman-ros-pkg (ADVRHumanoids, BSD-3-Clause),
  from its xacro expanded with xacro 2.1.1 (see README.md). Every number's provenance
  is listed in README.md next to this file. Lengths m, masses kg, inertia kg m^2,
  angles rad, torques N m.
-->
<mujoco model="coman">
  <!-- inertiafromgeom="false": only the explicit <inertial> elements define the mass
       distribution, so MuJoCo and Pinocchio see identical inertia. -->
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>

  <!-- 1 kHz, the controller rate. -->
  <option timestep="0.001" integrator="implicitfast" cone="elliptic"/>

  <default>
    <default class="coman">
      <!-- armature: reflected rotor inertia estimate; damping: small viscous estimate;
           frictionloss 0 (the URDF's damping 3.0 is a placeholder, see README). -->
      <joint armature="0.01" damping="0.1" frictionloss="0"/>
      <motor gear="1"/>
      <site group="5" size="0.005" rgba="1 0 0 1"/>
      <!-- Torque-limit classes (engineering estimates, the parameter tables, "Torque/velocity
           limits"): the same bound clamps the motor input and the joint actuator force. -->
      <default class="tau55">
        <joint actuatorfrcrange="-55 55"/>
        <motor ctrlrange="-55 55"/>
      </default>
      <default class="tau40">
        <joint actuatorfrcrange="-40 40"/>
        <motor ctrlrange="-40 40"/>
      </default>
      <default class="tau35">
        <joint actuatorfrcrange="-35 35"/>
        <motor ctrlrange="-35 35"/>
      </default>
      <default class="tau30">
        <joint actuatorfrcrange="-30 30"/>
        <motor ctrlrange="-30 30"/>
      </default>
      <default class="tau25">
        <joint actuatorfrcrange="-25 25"/>
        <motor ctrlrange="-25 25"/>
      </default>
      <default class="visual">
        <geom type="box" group="2" contype="0" conaffinity="0" density="0" material="shell"/>
      </default>
      <!-- Robot collision geoms touch only the floor/terrain (contype 1, conaffinity 1
           there); contype 1 / conaffinity 0 here means no self-collision. -->
      <default class="collision">
        <geom group="3" contype="1" conaffinity="0" density="0" condim="3" rgba="0.9 0.3 0.3 0.4"/>
        <!-- The flat sole: 0.20 x 0.10 x 0.04 box, centre (0.03, 0, -0.07) in the ankle
             frame (legs.urdf.xacro). Everything sole-specific lives in this class so
             a point-foot variant can swap the geom. solref/solimp: stiff contact, about
             1 mm penetration under the robot's weight (see README / tests). -->
        <default class="sole">
          <geom type="box" size="0.1 0.05 0.02" pos="0.03 0 -0.07"
            friction="1.0 0.02 0.001" condim="3" solref="0.01 1" solimp="0.95 0.99 0.001"/>
        </default>
      </default>
    </default>
  </default>

  <asset>
    <material name="shell" rgba="0.85 0.85 0.88 1"/>
    <material name="dark" rgba="0.25 0.25 0.28 1"/>
  </asset>

  <worldbody>
    <!-- Base: pelvis. pos = standing straight (keyframe "zero"): hip axes 0.5168 above the
         soles, sole-box centres at x = 0. -->
    <body name="Waist" pos="-0.03 0 0.5168" childclass="coman">
      <freejoint name="root"/>
      <inertial pos="-0.0263911 -0.000582164 0.0526323" mass="1.80087"
        fullinertia="5.1033e-03 6.2416e-03 2.4518e-03 -5.7171e-05 1.6921e-03 1.7226e-05"/>
      <!-- Waist.STL bbox x -0.104..0.053, y -0.063..0.063, z -0.052..0.151 -->
      <geom class="visual" pos="-0.0255 0 0.0495" size="0.0785 0.063 0.101"/>
      <geom name="pelvis_collision" class="collision" type="box" pos="-0.0255 0 0.0495" size="0.0785 0.063 0.101"/>
      <!-- imu_joint origin; orientation kept aligned with Waist (URDF imu_link has rpy pi/2 0 pi/2). -->
      <site name="imu" pos="-0.072 -0.0068 0.044"/>

      <!-- ===================== right leg ===================== -->
      <body name="RHipMot" pos="0 -0.023 0">
        <inertial pos="-0.000326968 -0.0235873 -0.000264965" mass="0.89258"
          fullinertia="4.7672e-04 5.4580e-04 5.1269e-04 -3.9937e-06 -2.4803e-06 -3.3390e-06"/>
        <joint name="RHipSag" class="tau55" axis="0 1 0" range="-1.9199 0.7854"/>
        <geom class="visual" pos="-0.008 -0.05 0.034" size="0.055 0.041 0.029" material="dark"/>
        <body name="RThighUpLeg" pos="0 -0.0496 0">
          <inertial pos="0.00125916 -0.0168964 -0.0589033" mass="1.02461"
            fullinertia="9.1657e-04 1.0485e-03 6.8637e-04 -1.4450e-06 -1.6685e-05 2.5493e-05"/>
          <joint name="RHipLat" class="tau55" axis="1 0 0" range="-1.0472 0.4363"/>
          <geom class="visual" pos="-0.01 -0.0055 -0.019" size="0.065 0.0595 0.081"/>
          <body name="RThighLowLeg" pos="0 0 -0.1024">
            <inertial pos="0.000987201 0.000670373 -0.0757168" mass="1.70011"
              fullinertia="3.8980e-03 3.9361e-03 9.0219e-04 1.7802e-06 2.6403e-05 4.5227e-05"/>
            <joint name="RHipYaw" class="tau35" axis="0 0 1" range="-0.8727 0.8727"/>
            <geom class="visual" pos="0 -0.001 -0.08" size="0.055 0.055 0.082"/>
            <body name="RLowLeg" pos="0 0 -0.1234">
              <inertial pos="0.00246127 -0.00530996 -0.0859895" mass="1.40982"
                fullinertia="4.0604e-03 4.0057e-03 1.2414e-03 1.1227e-05 1.2261e-05 5.1899e-04"/>
              <joint name="RKneeSag" class="tau55" axis="0 1 0" range="-0.1745 1.9199"/>
              <geom class="visual" pos="-0.002 -0.003 -0.0895" size="0.057 0.057 0.1315" material="dark"/>
              <!-- knee + shin, for fall detection (radius ~ half the Leg3.STL width) -->
              <geom name="r_shin_collision" class="collision" type="capsule" fromto="0 0 0 0 0 -0.14" size="0.05"/>
              <body name="RFootmot" pos="0 0 -0.201">
                <inertial pos="0.000880673 -0.000922249 0.000230385" mass="0.72992"
                  fullinertia="3.2034e-04 3.6584e-04 3.6065e-04 7.6346e-06 2.5430e-07 -3.6889e-06"/>
                <joint name="RAnkLat" class="tau35" axis="1 0 0" range="-0.6109 0.6109"/>
                <geom class="visual" pos="0.0045 -0.0075 0.002" size="0.0445 0.0375 0.04"/>
                <body name="RFoot">
                  <inertial pos="0.0096921 -0.00904602 -0.0430623" mass="0.66647"
                    fullinertia="1.2945e-03 1.5852e-03 1.3327e-03 -9.2388e-05 2.0080e-04 2.7599e-04"/>
                  <joint name="RAnkSag" class="tau55" axis="0 1 0" range="-1.2217 1.2217"/>
                  <geom class="visual" pos="0.03 0 -0.07" size="0.1 0.05 0.02" material="dark"/>
                  <geom name="r_sole_geom" class="sole"/>
                  <!-- centre of the sole-box bottom face, axes = foot frame -->
                  <site name="r_sole" pos="0.03 0 -0.09"/>
                  <site name="r_foot_front_left" pos="0.13 0.05 -0.09"/>
                  <site name="r_foot_front_right" pos="0.13 -0.05 -0.09"/>
                  <site name="r_foot_rear_left" pos="-0.07 0.05 -0.09"/>
                  <site name="r_foot_rear_right" pos="-0.07 -0.05 -0.09"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- ===================== left leg ===================== -->
      <body name="LHipMot" pos="0 0.023 0">
        <inertial pos="-0.000326968 0.0235873 -0.000264965" mass="0.89258"
          fullinertia="4.7672e-04 5.4580e-04 5.1269e-04 3.9937e-06 -2.4803e-06 3.3390e-06"/>
        <joint name="LHipSag" class="tau55" axis="0 1 0" range="-1.9199 0.7854"/>
        <geom class="visual" pos="-0.008 0.05 0.034" size="0.055 0.041 0.029" material="dark"/>
        <body name="LThighUpLeg" pos="0 0.0496 0">
          <inertial pos="0.00125916 0.0168964 -0.0589033" mass="1.02461"
            fullinertia="9.1657e-04 1.0485e-03 6.8637e-04 1.4450e-06 -1.6685e-05 -2.5493e-05"/>
          <joint name="LHipLat" class="tau55" axis="1 0 0" range="-0.4363 1.0472"/>
          <geom class="visual" pos="-0.01 0.0055 -0.019" size="0.065 0.0595 0.081"/>
          <body name="LThighLowLeg" pos="0 0 -0.1024">
            <inertial pos="0.000987201 -0.000670373 -0.0757168" mass="1.70011"
              fullinertia="3.8980e-03 3.9361e-03 9.0219e-04 -1.7802e-06 2.6403e-05 -4.5227e-05"/>
            <joint name="LHipYaw" class="tau35" axis="0 0 1" range="-0.8727 0.8727"/>
            <geom class="visual" pos="0 0.001 -0.08" size="0.055 0.055 0.082"/>
            <body name="LLowLeg" pos="0 0 -0.1234">
              <inertial pos="0.00246127 0.00530996 -0.0859895" mass="1.40982"
                fullinertia="4.0604e-03 4.0057e-03 1.2414e-03 -1.1227e-05 1.2261e-05 -5.1899e-04"/>
              <joint name="LKneeSag" class="tau55" axis="0 1 0" range="-0.1745 1.9199"/>
              <geom class="visual" pos="-0.002 0.003 -0.0895" size="0.057 0.057 0.1315" material="dark"/>
              <geom name="l_shin_collision" class="collision" type="capsule" fromto="0 0 0 0 0 -0.14" size="0.05"/>
              <body name="LFootmot" pos="0 0 -0.201">
                <inertial pos="0.000880673 0.000922249 0.000230385" mass="0.72992"
                  fullinertia="3.2034e-04 3.6584e-04 3.6065e-04 -7.6346e-06 2.5430e-07 3.6889e-06"/>
                <joint name="LAnkLat" class="tau35" axis="1 0 0" range="-0.6109 0.6109"/>
                <geom class="visual" pos="0.0045 0.0075 0.002" size="0.0445 0.0375 0.04"/>
                <body name="LFoot">
                  <inertial pos="0.0096921 0.00904602 -0.0430623" mass="0.66647"
                    fullinertia="1.2945e-03 1.5852e-03 1.3327e-03 9.2388e-05 2.0080e-04 -2.7599e-04"/>
                  <joint name="LAnkSag" class="tau55" axis="0 1 0" range="-1.2217 1.2217"/>
                  <geom class="visual" pos="0.03 0 -0.07" size="0.1 0.05 0.02" material="dark"/>
                  <geom name="l_sole_geom" class="sole"/>
                  <site name="l_sole" pos="0.03 0 -0.09"/>
                  <site name="l_foot_front_left" pos="0.13 0.05 -0.09"/>
                  <site name="l_foot_front_right" pos="0.13 -0.05 -0.09"/>
                  <site name="l_foot_rear_left" pos="-0.07 0.05 -0.09"/>
                  <site name="l_foot_rear_right" pos="-0.07 -0.05 -0.09"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- ===================== waist / torso ===================== -->
      <body name="DWL" pos="0.0202815 0 0.119121">
        <inertial pos="0.000429997 -0.00976503 0.0330112" mass="0.54589"
          fullinertia="9.7127e-04 7.4687e-04 6.2196e-04 -7.2101e-07 1.1440e-06 -1.7451e-04"/>
        <!-- roll axis pitched 20 deg up (cos 20, 0, sin 20), as in the URDF -->
        <joint name="WaistLat" class="tau40" axis="0.939693 0 0.34202" range="-0.5236 0.5235"/>
        <geom class="visual" pos="0.0005 0 0.0015" size="0.0445 0.032 0.0445" material="dark"/>
        <body name="DWS">
          <inertial pos="-0.00212734 0.00335752 -0.00100769" mass="0.75398"
            fullinertia="3.4093e-04 3.9582e-04 3.7450e-04 -6.2120e-06 -1.3863e-06 1.4430e-06"/>
          <joint name="WaistSag" class="tau40" axis="0 1 0" range="-0.3491 0.8727"/>
          <geom class="visual" pos="0 0 0.0015" size="0.044 0.058 0.0435" material="dark"/>
          <body name="DWYTorso" pos="0 0 0.0475">
            <inertial pos="-0.0358501 1.8286e-05 0.117557" mass="6.36172"
              fullinertia="3.4089e-02 3.0117e-02 2.5297e-02 -9.8309e-06 -7.5649e-04 6.2444e-06"/>
            <joint name="WaistYaw" class="tau40" axis="0 0 1" range="-1.3963 1.3962"/>
            <!-- Torso3.STL bbox x -0.139..0.071, y -0.111..0.111, z -0.014..0.240 -->
            <geom class="visual" pos="-0.034 0 0.113" size="0.105 0.111 0.127"/>
            <geom name="torso_collision" class="collision" type="box" pos="-0.034 0 0.113" size="0.105 0.111 0.127"/>

            <!-- ===================== right arm ===================== -->
            <body name="RShp" pos="-0.0149765 -0.0825 0.157708">
              <inertial pos="0.00995006 -0.038682 0.000164469" mass="0.56782"
                fullinertia="7.8337e-04 6.3400e-04 1.0081e-03 1.9036e-04 -3.0038e-06 4.3841e-06"/>
              <joint name="RShSag" class="tau30" axis="0 1 0" range="-3.4034 1.6581"/>
              <geom class="visual" pos="-0.005 -0.0615 0.001" size="0.067 0.0565 0.067" material="dark"/>
              <body name="RShr" pos="0 -0.0733 0">
                <inertial pos="-0.00389367 2.20222e-06 -0.0048616" mass="0.77684"
                  fullinertia="4.5813e-04 4.3089e-04 3.4175e-04 -2.4111e-07 9.2521e-06 -4.7217e-07"/>
                <joint name="RShLat" class="tau30" axis="1 0 0" range="-2.094 0.31415"/>
                <geom class="visual" pos="-0.008 -0.002 0.0005" size="0.037 0.046 0.0455" material="dark"/>
                <body name="RShy" pos="0 0 -0.0448085">
                  <inertial pos="0.00227142 -0.00710915 -0.0574552" mass="1.04623"
                    fullinertia="3.0935e-03 2.9182e-03 8.0830e-04 6.6703e-05 3.0222e-04 -5.2664e-04"/>
                  <joint name="RShYaw" class="tau25" axis="0 0 1" range="-1.5708 1.5708"/>
                  <geom class="visual" pos="-0.0045 -0.007 -0.0865" size="0.0525 0.052 0.0855"/>
                  <body name="RElb" pos="0.015 0 -0.135192">
                    <inertial pos="-0.000655534 -0.000934647 -0.000931013" mass="0.63307"
                      fullinertia="2.2599e-04 2.7781e-04 2.1879e-04 -2.6376e-07 -9.8007e-06 -2.0435e-06"/>
                    <joint name="RElbj" class="tau25" axis="0 1 0" range="-2.3562 0"/>
                    <geom class="visual" pos="-0.0075 0 -0.0055" size="0.0435 0.036 0.0415" material="dark"/>
                    <!-- Lumped Forearm + WrMot2 + WrMot3 (1.24824 kg), rigidly fixed at the
                         forearm-plate origin; COM/inertia by parallel axis (README). -->
                    <body name="RForearm" pos="-0.015 0 -0.1078">
                      <inertial pos="0 0 -0.042995047106" mass="1.24824"
                        fullinertia="1.964057198947e-03 1.964057198947e-03 1.07373e-03 0 0 0"/>
                      <!-- forearm plate to wrist (0.08688); radius 0.03 is an estimate (no bbox) -->
                      <geom class="visual" type="capsule" fromto="0 0 0 0 0 -0.08688" size="0.03"/>
                      <geom name="r_forearm_collision" class="collision" type="capsule" fromto="0 0 0 0 0 -0.08688" size="0.03"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>

            <!-- ===================== left arm ===================== -->
            <body name="LShp" pos="-0.0149765 0.0825 0.157708">
              <inertial pos="0.00995006 0.038682 0.000164469" mass="0.56782"
                fullinertia="7.8337e-04 6.3400e-04 1.0081e-03 -1.9036e-04 -3.0038e-06 -4.3841e-06"/>
              <joint name="LShSag" class="tau30" axis="0 1 0" range="-3.4034 1.6581"/>
              <geom class="visual" pos="-0.005 0.0615 0.001" size="0.067 0.0565 0.067" material="dark"/>
              <body name="LShr" pos="0 0.0733 0">
                <inertial pos="-0.00389367 -2.20222e-06 -0.0048616" mass="0.77684"
                  fullinertia="4.5813e-04 4.3089e-04 3.4175e-04 2.4111e-07 9.2521e-06 4.7217e-07"/>
                <joint name="LShLat" class="tau30" axis="1 0 0" range="-0.31415 2.094"/>
                <geom class="visual" pos="-0.008 0.002 0.0005" size="0.037 0.046 0.0455" material="dark"/>
                <body name="LShy" pos="0 0 -0.0448085">
                  <inertial pos="0.00227142 0.00710915 -0.0574552" mass="1.04623"
                    fullinertia="3.0935e-03 2.9182e-03 8.0830e-04 -6.6703e-05 3.0222e-04 5.2664e-04"/>
                  <joint name="LShYaw" class="tau25" axis="0 0 1" range="-1.5708 1.5708"/>
                  <geom class="visual" pos="-0.0045 0.007 -0.0865" size="0.0525 0.052 0.0855"/>
                  <body name="LElb" pos="0.015 0 -0.135192">
                    <inertial pos="-0.000655534 0.000934647 -0.000931013" mass="0.63307"
                      fullinertia="2.2599e-04 2.7781e-04 2.1879e-04 2.6376e-07 -9.8007e-06 2.0435e-06"/>
                    <joint name="LElbj" class="tau25" axis="0 1 0" range="-2.3562 0"/>
                    <geom class="visual" pos="-0.0075 0 -0.0055" size="0.0435 0.036 0.0415" material="dark"/>
                    <body name="LForearm" pos="-0.015 0 -0.1078">
                      <inertial pos="0 0 -0.042995047106" mass="1.24824"
                        fullinertia="1.964057198947e-03 1.964057198947e-03 1.07373e-03 0 0 0"/>
                      <geom class="visual" type="capsule" fromto="0 0 0 0 0 -0.08688" size="0.03"/>
                      <geom name="l_forearm_collision" class="collision" type="capsule" fromto="0 0 0 0 0 -0.08688" size="0.03"/>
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

  <actuator>
    <motor class="tau55" name="RHipSag" joint="RHipSag"/>
    <motor class="tau55" name="RHipLat" joint="RHipLat"/>
    <motor class="tau35" name="RHipYaw" joint="RHipYaw"/>
    <motor class="tau55" name="RKneeSag" joint="RKneeSag"/>
    <motor class="tau35" name="RAnkLat" joint="RAnkLat"/>
    <motor class="tau55" name="RAnkSag" joint="RAnkSag"/>
    <motor class="tau55" name="LHipSag" joint="LHipSag"/>
    <motor class="tau55" name="LHipLat" joint="LHipLat"/>
    <motor class="tau35" name="LHipYaw" joint="LHipYaw"/>
    <motor class="tau55" name="LKneeSag" joint="LKneeSag"/>
    <motor class="tau35" name="LAnkLat" joint="LAnkLat"/>
    <motor class="tau55" name="LAnkSag" joint="LAnkSag"/>
    <motor class="tau40" name="WaistLat" joint="WaistLat"/>
    <motor class="tau40" name="WaistSag" joint="WaistSag"/>
    <motor class="tau40" name="WaistYaw" joint="WaistYaw"/>
    <motor class="tau30" name="RShSag" joint="RShSag"/>
    <motor class="tau30" name="RShLat" joint="RShLat"/>
    <motor class="tau25" name="RShYaw" joint="RShYaw"/>
    <motor class="tau25" name="RElbj" joint="RElbj"/>
    <motor class="tau30" name="LShSag" joint="LShSag"/>
    <motor class="tau30" name="LShLat" joint="LShLat"/>
    <motor class="tau25" name="LShYaw" joint="LShYaw"/>
    <motor class="tau25" name="LElbj" joint="LElbj"/>
  </actuator>

  <sensor>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_accel" site="imu"/>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
  </sensor>

  <keyframe>
    <!-- q = 0, straight legs: hip axes 0.5168 above the floor (0.1024 + 0.1234 + 0.201 + 0.09),
         base x = -0.03 so the midpoint of the sole sites is at the world origin. -->
    <key name="zero" qpos="
      -0.03 0 0.5168 1 0 0 0
      0 0 0 0 0 0
      0 0 0 0 0 0
      0 0 0
      0 0 0 0
      0 0 0 0"/>
    <!-- IIT nominal crouch: HipSag -25 deg, KneeSag +50 deg, AnkSag -25 deg (= -0.436332312999,
         0.872664625997, -0.436332312999 rad), elbows -0.2 rad. Base x/y/z computed with
         mj_kinematics so that the sole-site midpoint is at (0, 0, 0) and both soles touch z = 0. -->
    <key name="stand" qpos="
      -0.040480932891 0 0.476812163507 1 0 0 0
      -0.436332312999 0 0 0.872664625997 0 -0.436332312999
      -0.436332312999 0 0 0.872664625997 0 -0.436332312999
      0 0 0
      0 0 0 -0.2
      0 0 0 -0.2"/>
  </keyframe>
</mujoco>
