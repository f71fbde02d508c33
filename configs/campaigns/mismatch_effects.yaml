# Which of the mismatch preset's effects (mavp.eval.realism) costs the NMPC its time on Table IV's tasks: the
# mismatched plant with one effect switched off at a time (axes apply after the variant). Session 18, on 22a9154
# (README "Against the thesis' numbers"): simple 2.87 s with all on, 2.82 without the lag, 3.15 without the mocap
# noise, 2.87 without the mass/cable errors, 2.56 without the wind; slalom 7.59 / 7.53 / 7.12 / 5.58 (3 of 4) / 5.50.
name: mismatch_effects
study: V-B
description: "Table IV's NMPC on the mismatched plant with one of its effects switched off at a time."
scenario: simple_task
seeds: 4
axes:
  - {name: task, path: scenario, values: [simple_task, slalom_task]}
  - name: effect
    values: [all, no_lag, no_wind, no_params, no_mocap]
    sets: [{},
           {fidelity.actuation_lag_s: 0.0, onboard.actuation_lag_s: 0.0},
           {fidelity.wind_mean_enu_m_s: [0.0, 0.0, 0.0], fidelity.wind_gust_std_m_s: 0.0},
           {fidelity.payload_mass_scale: 1.0, fidelity.cable_length_scale: 1.0},
           {fidelity.mocap.position_noise_std_m: 0.0, fidelity.mocap.orientation_noise_std_rad: 0.0,
            fidelity.mocap.dropout_probability: 0.0, fidelity.mocap.latency_s: 0.0}]
overrides: {duration_s: 30}
variants: [mismatch]
