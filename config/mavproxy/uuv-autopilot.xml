<?xml version='1.0' encoding='utf-8'?>
<paramfile>
  <vehicles>
    <parameters name="UUV">
      <param humanName="Heading/surge controller" name="UUV:PILOT_CTRL" documentation="Heading/surge controller. YAML: pilot.controller." user="Standard">
        <field name="Range">0 2</field>
        <values>
          <value code="0">ds-adrc</value>
          <value code="1">dsc</value>
          <value code="2">pid</value>
        </values>
      </param>
      <param humanName="Cruise speed over ground" name="UUV:WP_SPEED" documentation="Cruise speed over ground (paper: 1 m/s). YAML: pilot.cruise_speed_ms." user="Standard">
        <field name="Range">0 3</field>
        <field name="Units">m/s</field>
      </param>
      <param humanName="Use nav timestamps" name="UUV:NAV_PRED" documentation="Use nav timestamps: observers take each sample once at its measurement time, states are predicted to the control instant (0: every tick's nav is new and current, the paper's form). YAML: pilot.nav_timing." user="Standard">
        <field name="Range">0 1</field>
      </param>
      <param humanName="Schedule the DS-ADRC observers by their channel's measured sample interval and noise" name="UUV:NAV_SCHED" documentation="Schedule the DS-ADRC observers by their channel's measured sample interval and noise (ADH_ESO_WN, ADS_ESO_WN; NAV_PRED = 1): an observer faster than its samples support passes their noise to the thrusters. YAML: pilot.nav_schedule." user="Standard">
        <field name="Range">0 1</field>
      </param>
      <param humanName="Longest a sample is carried forward" name="UUV:NAV_PRED_MAX" documentation="Longest a sample is carried forward; older, the observers coast on their own estimate. YAML: pilot.nav_predict_max_s." user="Standard">
        <field name="Range">0 5</field>
        <field name="Units">s</field>
      </param>
    </parameters>
  </vehicles>
  <libraries>
    <parameters name="loiter">
      <param humanName="Drift freely within this distance of the loiter point" name="LOIT_RADIUS" documentation="Drift freely within this distance of the loiter point; pushed outside it, drive back. YAML: loiter.radius_m." user="Standard">
        <field name="Range">0.5 100</field>
        <field name="Units">m</field>
      </param>
      <param humanName="Approach speed per metre of distance to the loiter point" name="LOIT_SPEED_GAIN" documentation="Approach speed per metre of distance to the loiter point. YAML: loiter.speed_gain." user="Standard">
        <field name="Range">0.01 10</field>
        <field name="Units">1/s</field>
      </param>
      <param humanName="Slowest approach" name="LOIT_SPEED_MIN" documentation="Slowest approach (enough steerage to turn). YAML: loiter.speed_min_ms." user="Standard">
        <field name="Range">0 3</field>
        <field name="Units">m/s</field>
      </param>
      <param humanName="HOLD keeps station where it began" name="HOLD_KEEP_POS" documentation="HOLD keeps station where it began, as LOITER (MAVSDK's hold, QGC's Pause); 0: HOLD stops the thrusters and the vehicle drifts (ArduPilot Rover's Hold). YAML: loiter.hold_keeps_position." user="Standard">
        <field name="Range">0 1</field>
      </param>
    </parameters>
    <parameters name="mission">
      <param humanName="After the last mission item" name="MIS_DONE_BEHAVE" documentation="After the last mission item: HOLD where the vehicle is (keeping station if HOLD_KEEP_POS), LOITER at the last waypoint (ArduPilot Rover's parameter), or SURFACE. YAML: mission.done_behaviour." user="Standard">
        <field name="Range">0 2</field>
        <values>
          <value code="0">hold</value>
          <value code="1">loiter</value>
          <value code="2">surface</value>
        </values>
      </param>
    </parameters>
    <parameters name="guidance">
      <param humanName="Guidance law" name="LOS_LAW" documentation="Guidance law. YAML: guidance.law." user="Standard">
        <field name="Range">0 2</field>
        <values>
          <value code="0">los</value>
          <value code="1">ilos</value>
          <value code="2">alos</value>
        </values>
      </param>
      <param humanName="LOS lookahead distance Delta" name="LOS_DELTA" documentation="LOS lookahead distance Delta (paper: 2-6 hull lengths). YAML: guidance.lookahead_m." user="Standard">
        <field name="Range">0.5 50</field>
        <field name="Units">m</field>
      </param>
      <param humanName="Leg switch when distance to the waypoint &lt; R_accept" name="WP_RADIUS" documentation="Leg switch when distance to the waypoint &lt; R_accept. YAML: guidance.accept_radius_m." user="Standard">
        <field name="Range">0.1 50</field>
        <field name="Units">m</field>
      </param>
      <param humanName="Also switch legs once past the waypoint's perpendicular" name="WP_PASS" documentation="Also switch legs once past the waypoint's perpendicular (ArduPilot, PX4). YAML: guidance.switch_when_passed." user="Standard">
        <field name="Range">0 1</field>
      </param>
      <param humanName="Fly corners on arcs tangent to both legs" name="WP_FILLET" documentation="Fly corners on arcs tangent to both legs, cutting at most R_accept (0: the paper's legs, switched at R_accept). YAML: guidance.corner_arcs." user="Standard">
        <field name="Range">0 1</field>
      </param>
      <param humanName="Turn rate allowed on a corner arc" name="ATC_STR_RAT_MAX" documentation="Turn rate allowed on a corner arc: the vehicle slows to rate x radius. YAML: guidance.turn_rate_max_dps." user="Standard">
        <field name="Range">1 90</field>
        <field name="Units">deg/s</field>
      </param>
      <param humanName="Braking before and speeding up after a corner arc or pivot" name="WP_ACCEL" documentation="Braking before and speeding up after a corner arc or pivot. YAML: guidance.corner_accel_ms2." user="Standard">
        <field name="Range">0.01 2</field>
        <field name="Units">m/s^2</field>
      </param>
      <param humanName="Pivot on the spot at corners turning more than this" name="WP_PIVOT_ANGLE" documentation="Pivot on the spot at corners turning more than this (0: never). YAML: guidance.pivot_angle_deg." user="Standard">
        <field name="Range">0 180</field>
        <field name="Units">deg</field>
      </param>
      <param humanName="Turn rate of a pivot" name="WP_PIVOT_RATE" documentation="Turn rate of a pivot. YAML: guidance.pivot_rate_dps." user="Standard">
        <field name="Range">1 90</field>
        <field name="Units">deg/s</field>
      </param>
      <param humanName="Sideslip compensation off below this surge speed" name="LOS_SS_U0" documentation="Sideslip compensation off below this surge speed. YAML: guidance.sideslip_fade_start_ms." user="Standard">
        <field name="Range">0 3</field>
        <field name="Units">m/s</field>
      </param>
      <param humanName="Sideslip compensation fully on above this surge speed" name="LOS_SS_U1" documentation="Sideslip compensation fully on above this surge speed. YAML: guidance.sideslip_fade_full_ms." user="Standard">
        <field name="Range">0.01 3</field>
        <field name="Units">m/s</field>
      </param>
      <param humanName="Sideslip low-pass time constant" name="LOS_SS_TAU" documentation="Sideslip low-pass time constant (0: unfiltered, as printed). YAML: guidance.sideslip_filter_s." user="Standard">
        <field name="Range">0 60</field>
        <field name="Units">s</field>
      </param>
      <param humanName="Sideslip low-pass spans at least this many velocity sample intervals" name="LOS_SS_SAMPLES" documentation="Sideslip low-pass spans at least this many velocity sample intervals (NAV_PRED = 1): longer for a slow DVL. YAML: guidance.sideslip_filter_samples." user="Standard">
        <field name="Range">0 100</field>
      </param>
      <param humanName="Sideslip low-pass order" name="LOS_SS_ORDER" documentation="Sideslip low-pass order: 1 one stage of LOS_SS_TAU, 2 two stages of LOS_SS_TAU/2 (same lag, steeper roll-off for noisy or slow velocity). YAML: guidance.sideslip_filter_order." user="Standard">
        <field name="Range">1 2</field>
      </param>
      <param humanName="Sideslip compensation" name="LOS_SS_SRC" documentation="Sideslip compensation: 0 the crab measured over ground, atan2(v, u) (the paper); 1 the same less the crab the current triangle gives at the heading, plus the one it needs on the desired course (the current estimate's share no longer turns with the heading: for a hull whose sway a turn drives hard where the current is a large part of the speed over ground). YAML: guidance.sideslip_source." user="Standard">
        <field name="Range">0 1</field>
      </param>
      <param humanName="LOS_SS_SRC = 1" name="LOS_SS_WTAU" documentation="LOS_SS_SRC = 1: low-pass of the water-relative sideslip and speed and of the current estimate the current triangle is drawn with (longer than the sway's transient after a turn). YAML: guidance.sideslip_water_filter_s." user="Standard">
        <field name="Range">0.5 120</field>
        <field name="Units">s</field>
      </param>
      <param humanName="Integral LOS gain sigma" name="ILOS_SIGMA" documentation="Integral LOS gain sigma (Borhaug et al. 2008). YAML: guidance.ilos_sigma." user="Standard">
        <field name="Range">0 10</field>
      </param>
      <param humanName="Adaptive LOS sideslip adaptation gain" name="ALOS_GAMMA" documentation="Adaptive LOS sideslip adaptation gain (Fossen et al. 2015). YAML: guidance.alos_gamma." user="Standard">
        <field name="Range">0 1</field>
        <field name="Units">1/(m s)</field>
      </param>
      <param humanName="Adaptive LOS sideslip estimate limit" name="ALOS_BMAX" documentation="Adaptive LOS sideslip estimate limit. YAML: guidance.alos_beta_max_deg." user="Standard">
        <field name="Range">0 89</field>
        <field name="Units">deg</field>
      </param>
    </parameters>
    <parameters name="ds_adrc">
      <param humanName="Heading TD speed factor r" name="ADH_TD_R" documentation="Heading TD speed factor r. YAML: ds_adrc.heading.td_r." user="Standard">
        <field name="Range">0.01 100</field>
        <field name="Units">rad/s^2</field>
      </param>
      <param humanName="Heading TD filter step h0 of fhan" name="ADH_TD_H" documentation="Heading TD filter step h0 of fhan (paper 0.02; larger widens fhan's linear zone so noise does not make it bang-bang). YAML: ds_adrc.heading.td_h." user="Standard">
        <field name="Range">0.001 1</field>
        <field name="Units">s</field>
      </param>
      <param humanName="Turn-rate limit on the heading TD's rate v12" name="ADH_RATE_MAX" documentation="Turn-rate limit on the heading TD's rate v12 (0: none, as eq. 12). YAML: ds_adrc.heading.td_rate_max_dps." user="Standard">
        <field name="Range">0 360</field>
        <field name="Units">deg/s</field>
      </param>
      <param humanName="ESO fal linear band delta" name="ADH_DELTA" documentation="ESO fal linear band delta. YAML: ds_adrc.heading.fal_delta." user="Standard">
        <field name="Range">0.0001 10</field>
        <field name="Units">rad</field>
      </param>
      <param humanName="ESO gain beta11" name="ADH_BETA1" documentation="ESO gain beta11 (paper 100; default: observer bandwidth 6.5 rad/s, 3 w). YAML: ds_adrc.heading.beta1." user="Standard">
        <field name="Range">0 100000</field>
        <field name="Units">1/s</field>
      </param>
      <param humanName="ESO gain beta12" name="ADH_BETA2" documentation="ESO gain beta12 (paper 300; default 3 w^2 delta^0.5). YAML: ds_adrc.heading.beta2." user="Standard">
        <field name="Range">0 1000000</field>
      </param>
      <param humanName="ESO gain beta13" name="ADH_BETA3" documentation="ESO gain beta13 (paper 1000; default w^3 delta^0.75). YAML: ds_adrc.heading.beta3." user="Standard">
        <field name="Range">0 10000000</field>
      </param>
      <param humanName="Input gain b10" name="ADH_B0" documentation="Input gain b10 (model: 0.0595; paper prints 0.025). YAML: ds_adrc.heading.b0." user="Standard">
        <field name="Range">0.0001 10</field>
        <field name="Units">rad/s^2/(N m)</field>
      </param>
      <param humanName="First surface gain k11" name="ADH_K1" documentation="First surface gain k11. YAML: ds_adrc.heading.k1." user="Standard">
        <field name="Range">0 100</field>
        <field name="Units">1/s</field>
      </param>
      <param humanName="Second surface gain k12" name="ADH_K2" documentation="Second surface gain k12. YAML: ds_adrc.heading.k2." user="Standard">
        <field name="Range">0 100</field>
        <field name="Units">1/s</field>
      </param>
      <param humanName="DSC filter time constant tau11" name="ADH_TAU" documentation="DSC filter time constant tau11 (paper 0.1). YAML: ds_adrc.heading.tau." user="Standard">
        <field name="Range">0.001 10</field>
        <field name="Units">s</field>
      </param>
      <param humanName="Surfaces use the ESO's psi" name="ADH_FB_EST" documentation="Surfaces use the ESO's psi, r (z11, z12) carried to the control instant instead of the measurement carried there (NAV_PRED = 1 only). YAML: ds_adrc.heading.feedback_from_eso." user="Standard">
        <field name="Range">0 1</field>
      </param>
      <param humanName="Heading ESO bandwidth allowed at a heading noise density" name="ADH_ESO_WN" documentation="Heading ESO bandwidth allowed at a heading noise density (sigma^2 x sample interval) of 1e-5 rad^2 s (0.45 deg at 5 Hz), scaling as density^(-1/5); never above the bandwidth of ADH_BETA1-3 (0: not scheduled). YAML: ds_adrc.heading.eso_noise_bandwidth." user="Standard">
        <field name="Range">0 100</field>
        <field name="Units">rad/s</field>
      </param>
      <param humanName="tau11 spans at least this many heading sample intervals" name="ADH_TAU_SMP" documentation="tau11 spans at least this many heading sample intervals (NAV_SCHED = 1): 0.25 s for a 5 Hz heading, ADH_TAU at 50 Hz. YAML: ds_adrc.heading.tau_samples." user="Standard">
        <field name="Range">0 100</field>
      </param>
      <param humanName="ESO Euler substeps per control step" name="ADH_ESO_SUB" documentation="ESO Euler substeps per control step. YAML: ds_adrc.heading.eso_substeps." user="Standard">
        <field name="Range">1 64</field>
      </param>
      <param humanName="Surge TD speed factor r" name="ADS_TD_R" documentation="Surge TD speed factor r. YAML: ds_adrc.surge.td_r." user="Standard">
        <field name="Range">0.01 100</field>
        <field name="Units">m/s^2</field>
      </param>
      <param humanName="Surge TD filter step h0" name="ADS_TD_H" documentation="Surge TD filter step h0. YAML: ds_adrc.surge.td_h." user="Standard">
        <field name="Range">0.001 1</field>
        <field name="Units">s</field>
      </param>
      <param humanName="ESO fal linear band delta" name="ADS_DELTA" documentation="ESO fal linear band delta. YAML: ds_adrc.surge.fal_delta." user="Standard">
        <field name="Range">0.0001 10</field>
        <field name="Units">m/s</field>
      </param>
      <param humanName="ESO fal exponent" name="ADS_ALPHA" documentation="ESO fal exponent (paper leaves it open). YAML: ds_adrc.surge.fal_alpha." user="Standard">
        <field name="Range">0.01 1</field>
      </param>
      <param humanName="ESO gain beta21" name="ADS_BETA1" documentation="ESO gain beta21 (paper 100; default: observer bandwidth 4 rad/s, 2 w). YAML: ds_adrc.surge.beta1." user="Standard">
        <field name="Range">0 100000</field>
        <field name="Units">1/s</field>
      </param>
      <param humanName="ESO gain beta22" name="ADS_BETA2" documentation="ESO gain beta22 (paper 1000; default w^2 delta^0.5). YAML: ds_adrc.surge.beta2." user="Standard">
        <field name="Range">0 10000000</field>
      </param>
      <param humanName="Input gain b20" name="ADS_B0" documentation="Input gain b20 (model: 1/m11 = 0.0241; paper prints 0.06). YAML: ds_adrc.surge.b0." user="Standard">
        <field name="Range">0.0001 10</field>
        <field name="Units">m/s^2/N</field>
      </param>
      <param humanName="Surface gain k21" name="ADS_K1" documentation="Surface gain k21. YAML: ds_adrc.surge.k1." user="Standard">
        <field name="Range">0 100</field>
        <field name="Units">1/s</field>
      </param>
      <param humanName="Surface uses the ESO's speed z21 carried to the control instant instead of the measurement" name="ADS_FB_EST" documentation="Surface uses the ESO's speed z21 carried to the control instant instead of the measurement (NAV_PRED = 1 only). YAML: ds_adrc.surge.feedback_from_eso." user="Standard">
        <field name="Range">0 1</field>
      </param>
      <param humanName="Surge ESO bandwidth allowed at a speed noise density of 1e-4" name="ADS_ESO_WN" documentation="Surge ESO bandwidth allowed at a speed noise density of 1e-4 (m/s)^2 s (0.022 m/s at 5 Hz), scaling as density^(-1/3); never above the bandwidth of ADS_BETA1-2 (0: not scheduled). YAML: ds_adrc.surge.eso_noise_bandwidth." user="Standard">
        <field name="Range">0 100</field>
        <field name="Units">rad/s</field>
      </param>
      <param humanName="ESO Euler substeps per control step" name="ADS_ESO_SUB" documentation="ESO Euler substeps per control step. YAML: ds_adrc.surge.eso_substeps." user="Standard">
        <field name="Range">1 64</field>
      </param>
      <param humanName="Depth TD speed factor r" name="ADZ_TD_R" documentation="Depth TD speed factor r (largest acceleration). YAML: ds_adrc.depth.td_r." user="Standard">
        <field name="Range">0.001 10</field>
        <field name="Units">m/s^2</field>
      </param>
      <param humanName="Depth TD filter step h0 of fhan" name="ADZ_TD_H" documentation="Depth TD filter step h0 of fhan. YAML: ds_adrc.depth.td_h." user="Standard">
        <field name="Range">0.001 1</field>
        <field name="Units">s</field>
      </param>
      <param humanName="Depth ESO fal linear band delta" name="ADZ_DELTA" documentation="Depth ESO fal linear band delta. YAML: ds_adrc.depth.fal_delta." user="Standard">
        <field name="Range">0.0001 10</field>
        <field name="Units">m</field>
      </param>
      <param humanName="Depth ESO gain beta1" name="ADZ_BETA1" documentation="Depth ESO gain beta1 (bandwidth 2 rad/s: 3 w). YAML: ds_adrc.depth.beta1." user="Standard">
        <field name="Range">0 100000</field>
        <field name="Units">1/s</field>
      </param>
      <param humanName="Depth ESO gain beta2" name="ADZ_BETA2" documentation="Depth ESO gain beta2 (3 w^2 delta^0.5). YAML: ds_adrc.depth.beta2." user="Standard">
        <field name="Range">0 1000000</field>
      </param>
      <param humanName="Depth ESO gain beta3" name="ADZ_BETA3" documentation="Depth ESO gain beta3 (w^3 delta^0.75). YAML: ds_adrc.depth.beta3." user="Standard">
        <field name="Range">0 10000000</field>
      </param>
      <param humanName="Heave input gain b0 = 1/(m - Z_wdot)" name="ADZ_B0" documentation="Heave input gain b0 = 1/(m - Z_wdot) (model: 1/78.4 kg). YAML: ds_adrc.depth.b0." user="Standard">
        <field name="Range">1e-05 10</field>
        <field name="Units">m/s^2/N</field>
      </param>
      <param humanName="Depth first surface gain" name="ADZ_K1" documentation="Depth first surface gain. YAML: ds_adrc.depth.k1." user="Standard">
        <field name="Range">0 100</field>
        <field name="Units">1/s</field>
      </param>
      <param humanName="Heave-rate second surface gain" name="ADZ_K2" documentation="Heave-rate second surface gain. YAML: ds_adrc.depth.k2." user="Standard">
        <field name="Range">0 100</field>
        <field name="Units">1/s</field>
      </param>
      <param humanName="Depth DSC filter time constant" name="ADZ_TAU" documentation="Depth DSC filter time constant. YAML: ds_adrc.depth.tau." user="Standard">
        <field name="Range">0.001 10</field>
        <field name="Units">s</field>
      </param>
      <param humanName="Depth ESO Euler substeps per step" name="ADZ_ESO_SUB" documentation="Depth ESO Euler substeps per step. YAML: ds_adrc.depth.eso_substeps." user="Standard">
        <field name="Range">1 64</field>
      </param>
    </parameters>
    <parameters name="dsc">
      <param humanName="DSC first heading surface gain" name="DSC_K11" documentation="DSC first heading surface gain. YAML: dsc.k11." user="Standard">
        <field name="Range">0 100</field>
        <field name="Units">1/s</field>
      </param>
      <param humanName="DSC second heading surface gain" name="DSC_K12" documentation="DSC second heading surface gain. YAML: dsc.k12." user="Standard">
        <field name="Range">0 100</field>
        <field name="Units">1/s</field>
      </param>
      <param humanName="DSC filter time constant" name="DSC_TAU" documentation="DSC filter time constant. YAML: dsc.tau." user="Standard">
        <field name="Range">0.001 10</field>
        <field name="Units">s</field>
      </param>
      <param humanName="DSC surge surface gain" name="DSC_K21" documentation="DSC surge surface gain. YAML: dsc.k21." user="Standard">
        <field name="Range">0 100</field>
        <field name="Units">1/s</field>
      </param>
      <param humanName="DSC model uses the nav state's current" name="DSC_KNOW_CUR" documentation="DSC model uses the nav state's current (the paper's simulation; 0: assumes still water). YAML: dsc.knows_current." user="Standard">
        <field name="Range">0 1</field>
      </param>
    </parameters>
    <parameters name="pid">
      <param humanName="Heading error to desired turn rate" name="PID_HDG_P" documentation="Heading error to desired turn rate. YAML: pid.heading_p." user="Standard">
        <field name="Range">0 20</field>
        <field name="Units">1/s</field>
      </param>
      <param humanName="Desired turn-rate limit" name="PID_RATE_MAX" documentation="Desired turn-rate limit. YAML: pid.rate_max_dps." user="Standard">
        <field name="Range">1 360</field>
        <field name="Units">deg/s</field>
      </param>
      <param humanName="Turn-rate feed-forward" name="PID_STR_FF" documentation="Turn-rate feed-forward. YAML: pid.rate_ff." user="Standard">
        <field name="Range">0 1000</field>
        <field name="Units">N m s/rad</field>
      </param>
      <param humanName="Turn-rate P" name="PID_STR_P" documentation="Turn-rate P. YAML: pid.rate_p." user="Standard">
        <field name="Range">0 1000</field>
        <field name="Units">N m s/rad</field>
      </param>
      <param humanName="Turn-rate I" name="PID_STR_I" documentation="Turn-rate I. YAML: pid.rate_i." user="Standard">
        <field name="Range">0 1000</field>
        <field name="Units">N m/rad</field>
      </param>
      <param humanName="Turn-rate D" name="PID_STR_D" documentation="Turn-rate D. YAML: pid.rate_d." user="Standard">
        <field name="Range">0 1000</field>
        <field name="Units">N m s^2/rad</field>
      </param>
      <param humanName="Turn-rate integrator limit" name="PID_STR_IMAX" documentation="Turn-rate integrator limit. YAML: pid.rate_imax_nm." user="Standard">
        <field name="Range">0 100</field>
        <field name="Units">N m</field>
      </param>
      <param humanName="Speed feed-forward" name="PID_SPD_FF" documentation="Speed feed-forward. YAML: pid.speed_ff." user="Standard">
        <field name="Range">0 1000</field>
        <field name="Units">N s/m</field>
      </param>
      <param humanName="Speed P" name="PID_SPD_P" documentation="Speed P. YAML: pid.speed_p." user="Standard">
        <field name="Range">0 1000</field>
        <field name="Units">N s/m</field>
      </param>
      <param humanName="Speed I" name="PID_SPD_I" documentation="Speed I. YAML: pid.speed_i." user="Standard">
        <field name="Range">0 1000</field>
        <field name="Units">N/m</field>
      </param>
      <param humanName="Speed integrator limit" name="PID_SPD_IMAX" documentation="Speed integrator limit. YAML: pid.speed_imax_n." user="Standard">
        <field name="Range">0 500</field>
        <field name="Units">N</field>
      </param>
      <param humanName="Depth error to desired heave rate" name="PIDZ_POS_P" documentation="Depth error to desired heave rate. YAML: pid.depth.position_p." user="Standard">
        <field name="Range">0 10</field>
        <field name="Units">1/s</field>
      </param>
      <param humanName="Heave-rate error to force" name="PIDZ_VEL_P" documentation="Heave-rate error to force. YAML: pid.depth.velocity_p." user="Standard">
        <field name="Range">0 5000</field>
        <field name="Units">N s/m</field>
      </param>
      <param humanName="Heave-rate integrator" name="PIDZ_VEL_I" documentation="Heave-rate integrator (holds the net buoyancy). YAML: pid.depth.velocity_i." user="Standard">
        <field name="Range">0 5000</field>
        <field name="Units">N/m</field>
      </param>
      <param humanName="Heave integrator limit" name="PIDZ_IMAX" documentation="Heave integrator limit. YAML: pid.depth.imax_n." user="Standard">
        <field name="Range">0 100</field>
        <field name="Units">N</field>
      </param>
      <param humanName="Low-pass of the heave rate differenced" name="PIDZ_VEL_TAU" documentation="Low-pass of the heave rate differenced. YAML: pid.depth.velocity_filter_s." user="Standard">
        <field name="Range">0 5</field>
        <field name="Units">s</field>
      </param>
    </parameters>
    <parameters name="failsafe">
      <param humanName="A depth older than this is stale" name="FS_DEPTH_TOUT" documentation="A depth older than this is stale: the vertical thruster stops, depth modes are refused. YAML: failsafe.depth_timeout_s." user="Standard">
        <field name="Range">0.1 10</field>
        <field name="Units">s</field>
      </param>
      <param humanName="Action when the depth goes stale below the surface" name="FS_DEPTH_ACT" documentation="Action when the depth goes stale below the surface: SURFACE (the vertical thruster up, open loop) or HOLD (station keeping; unpowered, the buoyant vehicle rises). YAML: failsafe.depth_action." user="Standard">
        <field name="Range">0 1</field>
        <values>
          <value code="0">surface</value>
          <value code="1">hold</value>
        </values>
      </param>
      <param humanName="Depth more than this from the depth loop's reference for FS_DEPTH_ERR_T" name="FS_DEPTH_ERR" documentation="Depth more than this from the depth loop's reference for FS_DEPTH_ERR_T: SURFACE (0: off). YAML: failsafe.depth_error_m." user="Standard">
        <field name="Range">0 100</field>
        <field name="Units">m</field>
      </param>
      <param humanName="How long the depth error may last" name="FS_DEPTH_ERR_T" documentation="How long the depth error may last. YAML: failsafe.depth_error_s." user="Standard">
        <field name="Range">0.5 600</field>
        <field name="Units">s</field>
      </param>
      <param humanName="The DVL's altitude over the seabed below this" name="FS_ALT_MIN" documentation="The DVL's altitude over the seabed below this, below the surface: SURFACE (0: off). YAML: failsafe.min_altitude_m." user="Standard">
        <field name="Range">0 100</field>
        <field name="Units">m</field>
      </param>
      <param humanName="Navigation older than this" name="FS_NAV_TOUT" documentation="Navigation older than this: thrusters stop, mode HOLD. YAML: failsafe.nav_timeout_s." user="Standard">
        <field name="Range">0.05 10</field>
        <field name="Units">s</field>
      </param>
      <param humanName="ESC status older than this" name="FS_ESC_TOUT" documentation="ESC status older than this (or a bus fault) while armed: disarm. YAML: failsafe.esc_timeout_s." user="Standard">
        <field name="Range">0.05 10</field>
        <field name="Units">s</field>
      </param>
      <param humanName="No GCS heartbeat for this long" name="FS_GCS_TOUT" documentation="No GCS heartbeat for this long (after one was seen): FS_GCS_ACT. YAML: failsafe.gcs_timeout_s." user="Standard">
        <field name="Range">1 600</field>
        <field name="Units">s</field>
      </param>
      <param humanName="Action on GCS loss" name="FS_GCS_ACT" documentation="Action on GCS loss. YAML: failsafe.gcs_action." user="Standard">
        <field name="Range">0 2</field>
        <values>
          <value code="0">continue</value>
          <value code="1">hold</value>
          <value code="2">rtl</value>
        </values>
      </param>
      <param humanName="Estimated position uncertainty" name="FS_POS_SIGMA" documentation="Estimated position uncertainty (one sigma, onboard estimator) above this: arming refused, and armed the position failsafe FS_POS_ACT (0: no limit). YAML: failsafe.position_sigma_m." user="Standard">
        <field name="Range">0 10000</field>
        <field name="Units">m</field>
      </param>
      <param humanName="Action when the position is more uncertain than FS_POS_SIGMA" name="FS_POS_ACT" documentation="Action when the position is more uncertain than FS_POS_SIGMA: report (fly on by dead reckoning) or hold (HOLD, thrusters stopped: a positively buoyant hull surfaces for a fix; ArduPilot Rover's FS_EKF_ACTION). YAML: failsafe.position_action." user="Standard">
        <field name="Range">0 1</field>
        <values>
          <value code="0">report</value>
          <value code="1">hold</value>
        </values>
      </param>
      <param humanName="Velocity over ground not measured" name="FS_DVL_TOUT" documentation="Velocity over ground not measured (DVL bottom lock lost) this long: FS_DVL_ACT. YAML: failsafe.velocity_timeout_s." user="Standard">
        <field name="Range">0 600</field>
        <field name="Units">s</field>
      </param>
      <param humanName="Action when bottom lock is lost" name="FS_DVL_ACT" documentation="Action when bottom lock is lost: crab (go on; LOS learns the crab angle from the cross-track error, as ALOS), hold, or loiter. YAML: failsafe.velocity_action." user="Standard">
        <field name="Range">0 2</field>
        <values>
          <value code="0">crab</value>
          <value code="1">hold</value>
          <value code="2">loiter</value>
        </values>
      </param>
      <param humanName="Consecutive loop overruns that switch to HOLD" name="FS_OVR_BURST" documentation="Consecutive loop overruns that switch to HOLD (the overrun failsafe; 0: off). YAML: failsafe.overrun_burst." user="Standard">
        <field name="Range">0 1000</field>
      </param>
    </parameters>
    <parameters name="arming">
      <param humanName="Pre-arm checks to run" name="ARMING_CHECK" documentation="Pre-arm checks to run, a bitmask (ArduPilot's bits): 1 all, 2 depth sensor (baro), 8 GPS, 16 navigation (INS), 32 parameters, 256 battery, 1024 logging; the UUV's: 2^24 DVL, 2^25 acoustic positioning, 2^26 ESCs, 2^27 clock sync; 0 none (the mode's own needs and the fence are always checked). YAML: arming.checks." user="Standard">
        <field name="Range">0 268435455</field>
        <field name="Bitmask">0:All,1:Barometer (depth sensor),3:GPS,4:Navigation (INS),5:Parameters,8:Battery Level,10:Logging Available,24:DVL,25:Acoustic positioning,26:ESC status,27:Clock sync</field>
      </param>
    </parameters>
    <parameters name="battery">
      <param humanName="Arming refused below this pack voltage" name="BATT_ARM_VOLT" documentation="Arming refused below this pack voltage (0: off). YAML: battery.arm_voltage_v." user="Standard">
        <field name="Range">0 100</field>
        <field name="Units">V</field>
      </param>
      <param humanName="Arming refused with less than this charge left" name="BATT_ARM_MAH" documentation="Arming refused with less than this charge left (0: off; needs BATT_CAPACITY). YAML: battery.arm_mah." user="Standard">
        <field name="Range">0 1000000</field>
        <field name="Units">mAh</field>
      </param>
      <param humanName="Pack capacity" name="BATT_CAPACITY" documentation="Pack capacity (0: remaining unknown; default a Blue Robotics 18 Ah pack). YAML: battery.capacity_mah." user="Standard">
        <field name="Range">0 1000000</field>
        <field name="Units">mAh</field>
      </param>
      <param humanName="Low battery below this voltage for BATT_LOW_TIMER" name="BATT_LOW_VOLT" documentation="Low battery below this voltage for BATT_LOW_TIMER (0: off). YAML: battery.low_voltage_v." user="Standard">
        <field name="Range">0 100</field>
        <field name="Units">V</field>
      </param>
      <param humanName="Critical battery below this voltage for BATT_LOW_TIMER" name="BATT_CRT_VOLT" documentation="Critical battery below this voltage for BATT_LOW_TIMER (0: off). YAML: battery.critical_voltage_v." user="Standard">
        <field name="Range">0 100</field>
        <field name="Units">V</field>
      </param>
      <param humanName="Low battery when less than this charge is left" name="BATT_LOW_MAH" documentation="Low battery when less than this charge is left (0: off). YAML: battery.low_mah." user="Standard">
        <field name="Range">0 1000000</field>
        <field name="Units">mAh</field>
      </param>
      <param humanName="Critical battery when less than this charge is left" name="BATT_CRT_MAH" documentation="Critical battery when less than this charge is left (0: off). YAML: battery.critical_mah." user="Standard">
        <field name="Range">0 1000000</field>
        <field name="Units">mAh</field>
      </param>
      <param humanName="The voltage must stay below a threshold this long" name="BATT_LOW_TIMER" documentation="The voltage must stay below a threshold this long (sag under load is not a low battery). YAML: battery.low_timer_s." user="Standard">
        <field name="Range">0 120</field>
        <field name="Units">s</field>
      </param>
      <param humanName="Action on a low battery" name="BATT_FS_LOW_ACT" documentation="Action on a low battery (ArduPilot Rover's numbers). YAML: battery.low_action." user="Standard">
        <field name="Range">0 2</field>
        <values>
          <value code="0">none</value>
          <value code="1">rtl</value>
          <value code="2">hold</value>
        </values>
      </param>
      <param humanName="Action on a critical battery" name="BATT_FS_CRT_ACT" documentation="Action on a critical battery. YAML: battery.critical_action." user="Standard">
        <field name="Range">0 2</field>
        <values>
          <value code="0">none</value>
          <value code="1">rtl</value>
          <value code="2">hold</value>
        </values>
      </param>
    </parameters>
    <parameters name="motor_test">
      <param humanName="Largest thrust a motor test may ask for" name="MOT_TEST_MAX" documentation="Largest thrust a motor test may ask for, as a share of full thrust. YAML: motor_test.max_percent." user="Standard">
        <field name="Range">0 100</field>
        <field name="Units">%</field>
      </param>
      <param humanName="Longest a motor test may run" name="MOT_TEST_TMAX" documentation="Longest a motor test may run. YAML: motor_test.max_time_s." user="Standard">
        <field name="Range">0.1 60</field>
        <field name="Units">s</field>
      </param>
    </parameters>
    <parameters name="fence">
      <param humanName="Act on the uploaded fence" name="FENCE_ENABLE" documentation="Act on the uploaded fence (no fence uploaded: nothing to breach). YAML: fence.enable." user="Standard">
        <field name="Range">0 1</field>
      </param>
      <param humanName="On a breach" name="FENCE_ACTION" documentation="On a breach: report only, RTL (HOLD without a home), HOLD, or LOITER where the breach was seen (3 is this vehicle's, not Rover's). YAML: fence.action." user="Standard">
        <field name="Range">0 3</field>
        <values>
          <value code="0">report</value>
          <value code="1">rtl</value>
          <value code="2">hold</value>
          <value code="3">loiter</value>
        </values>
      </param>
    </parameters>
    <parameters name="sysid">
      <param humanName="Cruise speed of the identification manoeuvre's settle and yaw segments" name="SID_SPEED" documentation="Cruise speed of the identification manoeuvre's settle and yaw segments (SYSID mode). YAML: sysid.speed_ms." user="Standard">
        <field name="Range">0.1 3</field>
        <field name="Units">m/s</field>
      </param>
      <param humanName="The manoeuvre's yaw-moment excitation" name="SID_MOMENT" documentation="The manoeuvre's yaw-moment excitation, as a share of the pair's full moment (2 MIX_ARM THR_MAX_N). YAML: sysid.moment_percent." user="Standard">
        <field name="Range">1 50</field>
        <field name="Units">%</field>
      </param>
      <param humanName="The zigzag's heading switch angle either side of its start" name="SID_ZZ_DEG" documentation="The zigzag's heading switch angle either side of its start (the classic 10/10). YAML: sysid.zigzag_deg." user="Standard">
        <field name="Range">2 45</field>
        <field name="Units">deg</field>
      </param>
      <param humanName="The manoeuvre's closed loops" name="SID_B0_SCALE" documentation="The manoeuvre's closed loops (its heading and speed holds) use b0 this many times ADH_B0 and ADS_B0: on a hull not identified yet a b0 above the true one only slows them, one below it makes them chatter. YAML: sysid.b0_scale." user="Standard">
        <field name="Range">1 10</field>
      </param>
      <param humanName="SYSID ends in HOLD when either thruster reverses hard more often than this over the last 30 s" name="SID_REV_MAX" documentation="SYSID ends in HOLD when either thruster reverses hard more often than this over the last 30 s (its PRBS asks for under 15 a minute; 0: never). YAML: sysid.max_reversals_per_min." user="Standard">
        <field name="Range">0 600</field>
        <field name="Units">1/min</field>
      </param>
      <param humanName="SYSID ends in HOLD when the vehicle is farther than this from where the manoeuvre began" name="SID_RADIUS" documentation="SYSID ends in HOLD when the vehicle is farther than this from where the manoeuvre began (it drifts with the water: 0.5 m/s of current is 180 m in its 6 minutes). YAML: sysid.radius_m." user="Standard">
        <field name="Range">10 10000</field>
        <field name="Units">m</field>
      </param>
      <param humanName="Depth of the manoeuvre's heave segments" name="SID_DEPTH" documentation="Depth of the manoeuvre's heave segments, flown last when a depth is measured (0: none). YAML: sysid.heave_depth_m." user="Standard">
        <field name="Range">0 100</field>
        <field name="Units">m</field>
      </param>
      <param humanName="The heave segment's vertical force excitation" name="SID_HEAVE" documentation="The heave segment's vertical force excitation, as a share of the vertical thruster's (THR_V_MAX_N). YAML: sysid.heave_force_percent." user="Standard">
        <field name="Range">1 80</field>
        <field name="Units">%</field>
      </param>
    </parameters>
    <parameters name="log">
      <param humanName="Write the control log while disarmed too" name="LOG_DISARMED" documentation="Write the control log while disarmed too (as ArduPilot's LOG_DISARMED; 0: from arming to disarming only). YAML: log.disarmed." user="Standard">
        <field name="Range">0 1</field>
      </param>
    </parameters>
    <parameters name="mavlink">
      <param humanName="Mission item 0 on the wire" name="MIS_ITEM0_HOME" documentation="Mission item 0 on the wire: spec (the first item: PX4, MAVSDK's Mission plugin), home (ArduPilot: QGC, MAVProxy, Mission Planner), or auto: per upload, home when item 0 is a waypoint in an absolute-altitude global frame, as those GCSs write the home. YAML: mavlink.item0_is_home. Cannot change while armed." user="Standard">
        <field name="Range">0 2</field>
        <values>
          <value code="0">spec</value>
          <value code="1">home</value>
          <value code="2">auto</value>
        </values>
      </param>
    </parameters>
    <parameters name="depth">
      <param humanName="Specific gravity of the water for depth from pressure" name="BARO_SPEC_GRAV" documentation="Specific gravity of the water for depth from pressure: 1.0 fresh, 1.024 salt (ArduSub's parameter; density = 1000 kg/m^3 x it). YAML: depth.specific_gravity." user="Standard">
        <field name="Range">0.9 1.1</field>
      </param>
      <param humanName="Depth controller" name="DEPTH_CTRL" documentation="Depth controller: DS-ADRC (the paper's structure in heave) or a PID. YAML: depth.controller." user="Standard">
        <field name="Range">0 1</field>
        <values>
          <value code="0">ds-adrc</value>
          <value code="1">pid</value>
        </values>
      </param>
      <param humanName="Fastest descent the depth reference asks" name="DEPTH_SPD_DN" documentation="Fastest descent the depth reference asks. YAML: depth.descent_speed_ms." user="Standard">
        <field name="Range">0.01 1</field>
        <field name="Units">m/s</field>
      </param>
      <param humanName="Fastest ascent the depth reference asks" name="DEPTH_SPD_UP" documentation="Fastest ascent the depth reference asks. YAML: depth.ascent_speed_ms." user="Standard">
        <field name="Range">0.01 1</field>
        <field name="Units">m/s</field>
      </param>
      <param humanName="Deepest a mission" name="DEPTH_MAX" documentation="Deepest a mission, target or hold may ask (m). YAML: depth.max_depth_m." user="Standard">
        <field name="Range">0.5 1000</field>
        <field name="Units">m</field>
      </param>
    </parameters>
    <parameters name="mixer">
      <param humanName="Thrust of the vertical thruster at full RPM" name="THR_V_MAX_N" documentation="Thrust of the vertical thruster at full RPM. YAML: mixer.vertical_max_thrust_n. Cannot change while armed." user="Standard">
        <field name="Range">1 1000</field>
        <field name="Units">N</field>
      </param>
      <param humanName="RPM limit of the vertical thruster" name="THR_V_MAX_RPM" documentation="RPM limit of the vertical thruster. YAML: mixer.vertical_max_rpm. Cannot change while armed." user="Standard">
        <field name="Range">1 20000</field>
        <field name="Units">rpm</field>
      </param>
      <param humanName="Lateral distance of each thruster from the centreline" name="MIX_ARM" documentation="Lateral distance of each thruster from the centreline. YAML: mixer.arm_m. Cannot change while armed." user="Standard">
        <field name="Range">0.01 2</field>
        <field name="Units">m</field>
      </param>
      <param humanName="Thrust of one thruster at full RPM" name="THR_MAX_N" documentation="Thrust of one thruster at full RPM. YAML: mixer.max_thrust_n. Cannot change while armed." user="Standard">
        <field name="Range">1 1000</field>
        <field name="Units">N</field>
      </param>
      <param humanName="RPM limit of one thruster" name="THR_MAX_RPM" documentation="RPM limit of one thruster. YAML: mixer.max_rpm. Cannot change while armed." user="Standard">
        <field name="Range">1 20000</field>
        <field name="Units">rpm</field>
      </param>
      <param humanName="Thrust astern over thrust ahead at the same RPM" name="THR_ASTERN" documentation="Thrust astern over thrust ahead at the same RPM (real propellers 0.6-0.8; 1: the MkII's symmetric curve). YAML: mixer.astern_ratio. Cannot change while armed." user="Standard">
        <field name="Range">0.1 1</field>
      </param>
      <param humanName="The motors' lag spinning up" name="THR_TAU_UP" documentation="The motors' lag spinning up (|RPM| growing towards the command): DS-ADRC's observers are told the thrust through this lag instead of the command (uuv-identify's spin-up; 0: the command, as the paper). YAML: mixer.lag_up_s. Cannot change while armed." user="Standard">
        <field name="Range">0 2</field>
        <field name="Units">s</field>
      </param>
      <param humanName="The motors' lag spinning down or reversing" name="THR_TAU_DN" documentation="The motors' lag spinning down or reversing (uuv-identify's spin-down; 0: THR_TAU_UP). YAML: mixer.lag_down_s. Cannot change while armed." user="Standard">
        <field name="Range">0 2</field>
        <field name="Units">s</field>
      </param>
    </parameters>
  </libraries>
</paramfile>
