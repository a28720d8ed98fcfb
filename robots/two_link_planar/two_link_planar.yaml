# armctl controller config: two-link planar elbow arm (Lewis-Dawson-Abdallah Example 3.2-2).
# Every field is required; units are in the names. See README.md "Config file format".
robot:
  name: two_link_planar
  urdf: two_link_planar.urdf          # relative to this file
  gravity_m_s2: 9.8                   # the book's g

bus:
  url: "udp:239.74.163.2:43113"       # host bus; on a CAN kernel: socketcan:can0 / socketcan:vcan0
  feedback_timeout_us: 600            # realtime clock: replies must arrive within this of the tick
  free_feedback_timeout_ms: 1000      # free clock (lockstep tests): a tick waits this long at most
  max_missed_ticks: 20                # fault (torque off) after this many ticks without a reply from a joint

loop:
  rate_hz: 1000
  clock: realtime                     # realtime | free (ticks back to back, each waits for feedback)
  rt_priority: 80                     # SCHED_FIFO priority (0: don't ask)
  cpu: -1                             # pin the RT thread (-1: don't)

telemetry:
  lcm_url: "udpm://239.255.76.67:7667?ttl=0"
  state_decimation: 1                 # ARMCTL_STATE every tick
  stats_period_ms: 100                # ARMCTL_STATS at 10 Hz

control:
  law: pid                            # per-joint PID with anti-windup
  estimator: filtered_derivative      # (4.5.7); or "drive": the velocity the drive reports
  estimator_nu: 0.8                   # filter pole: v_k = nu v_{k-1} + (1-nu)(q_k - q_{k-1})/T

trajectory:
  start_delay_s: 0.5                  # from the measured pose to waypoint 0 in this time, then go
  waypoints:                          # quintic segments; the arm starts hanging (q1 = -pi/2)
    - { t_s: 0.0, q_rad: [-1.5708, 0.0] }
    - { t_s: 2.0, q_rad: [-0.6, 1.2] }
    - { t_s: 4.0, q_rad: [0.2, -0.8] }
    - { t_s: 6.0, q_rad: [-0.9, 0.6] }
    - { t_s: 8.0, q_rad: [-1.5708, 0.0] }

joints:
  - name: shoulder
    q_min_rad: -3.0
    q_max_rad: 3.0
    tau_max_Nm: 60.0                  # gravity alone needs up to (m1+m2) g a1 + m2 g a2 = 29.4 N m
    drive: { protocol: mit, can_id: 0x01, reply_id: 0x101, p_max_rad: 6.5, v_max_rad_s: 30.0,
             t_max_Nm: 80.0, kp_max: 500.0, kd_max: 5.0 }
    pid: { kp: 900.0, ki: 3000.0, kd: 60.0, i_limit_Nm: 45.0, antiwindup: back_calculation, kaw_1_s: 30.0 }
  - name: elbow
    q_min_rad: -3.0
    q_max_rad: 3.0
    tau_max_Nm: 30.0                  # gravity needs up to m2 g a2 = 9.8 N m
    drive: { protocol: mit, can_id: 0x02, reply_id: 0x102, p_max_rad: 6.5, v_max_rad_s: 30.0,
             t_max_Nm: 40.0, kp_max: 500.0, kd_max: 5.0 }
    pid: { kp: 400.0, ki: 1500.0, kd: 25.0, i_limit_Nm: 20.0, antiwindup: back_calculation, kaw_1_s: 30.0 }
