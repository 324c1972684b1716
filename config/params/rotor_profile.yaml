# rotor_profile parameters (ros2 run hvtir_vibration rotor_profile --ros-args --params-file THIS).
/**:  # whichever node is given this file, in any namespace: a key rotor_profile misses /robot1/rotor_profile
  ros__parameters:
    profile: landing            # landing (MODEL.md section 6) or a CSV file time_s,rotor_a..rotor_d
    model_config: ""            # for the hover speed (empty: shipped lab config)
    rate_hz: 100.0
    start_delay_s: 2.0          # s of hover first (the comparator's still interval)
    wait_for_subscribers: 0     # the delay begins once this many subscribe to the commands (bringup --simulated: its nodes)
    loop: false
    hold_s: 0.5
    ramp_s: 2.0
    stopped_s: 1.5
