$schema: "https://json-schema.org/draft/2020-12/schema"
title: Configuration of the MR damper cascaded-control replication
description: >
  Every section is closed (additionalProperties: false), so a misspelt key is
  an error rather than a silently ignored setting.  Units are in key names.
  Durations, epochs, rates and counts have maxima far above every value of
  config/config.yaml and .test/config.yaml: a value beyond them is a typo (an
  extra digit, minutes for seconds) that would otherwise run for hours.  Lists
  in which a repeated entry makes no sense (a repeated current or frequency
  gives two tests of one id) have unique items.
type: object
additionalProperties: false
required: [seed, measured, testbed, calibration, protocol, characteristics, figures, identification,
           identification_study, control, simulation, seat, monte_carlo, recordings]

$defs:
  positive: {type: number, exclusiveMinimum: 0}
  nonnegative: {type: number, minimum: 0}
  current: {type: number, minimum: 0, maximum: 2, description: "coil current [A], drive board limit 2 A"}
  frequency: {type: number, exclusiveMinimum: 0, maximum: 1000}
  damper:
    type: object
    additionalProperties: false
    required: [alpha_a, alpha_b, c0_a, c0_b, c1_a, c1_b, k0, k1, f0, gamma, beta, A, n, i_sat]
    properties:
      alpha_a: {$ref: "#/$defs/nonnegative"}
      alpha_b: {$ref: "#/$defs/nonnegative"}
      c0_a: {$ref: "#/$defs/positive"}
      c0_b: {$ref: "#/$defs/nonnegative"}
      c1_a: {$ref: "#/$defs/positive"}
      c1_b: {$ref: "#/$defs/nonnegative"}
      k0: {$ref: "#/$defs/nonnegative"}
      k1: {$ref: "#/$defs/nonnegative"}
      f0: {type: number}
      gamma: {type: number}
      beta: {type: number}
      A: {$ref: "#/$defs/positive"}
      n: {type: number, minimum: 0.5, maximum: 10}
      i_sat: {$ref: "#/$defs/positive"}
  damper_overrides:
    type: object
    additionalProperties: false
    properties: {alpha_a: {type: number}, alpha_b: {type: number}, c0_a: {type: number}, c0_b: {type: number},
                 c1_a: {type: number}, c1_b: {type: number}, k0: {type: number}, k1: {type: number}, f0: {type: number},
                 gamma: {type: number}, beta: {type: number}, A: {type: number}, n: {type: number, minimum: 0.5, maximum: 10},
                 i_sat: {type: number, exclusiveMinimum: 0}}
  lm_settings:
    type: object
    additionalProperties: false
    properties:
      max_epochs: {type: integer, minimum: 0, maximum: 10000}
      min_grad: {type: number, minimum: 0}
      mu0: {type: number, exclusiveMinimum: 0}
      mu_dec: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      mu_inc: {type: number, exclusiveMinimum: 1}
      mu_max: {type: number, exclusiveMinimum: 0}
      max_fail: {type: integer, minimum: 1, maximum: 1000000000}  # 1000000 (above max_epochs): never stops early
      goal: {type: number, minimum: 0}
  currents:
    type: array
    minItems: 1
    uniqueItems: true
    items: {$ref: "#/$defs/current"}
  recording_views:
    type: object
    minProperties: 1
    description: "view title -> channels (one unit per view; checked against recordings.units)"
    additionalProperties: {type: array, minItems: 1, uniqueItems: true, items: {type: string}}

properties:
  seed: {type: integer, minimum: 0}

  measured:
    type: object
    additionalProperties: false
    required: [calibration_dir, validation_dir, pattern]
    properties:
      calibration_dir: {type: string, minLength: 1}
      validation_dir: {type: string, minLength: 1}
      pattern: {type: string, minLength: 1}

  testbed:
    type: object
    additionalProperties: false
    required: [damper, driver, force_dynamics, thermal, sensors, integration]
    properties:
      damper: {$ref: "#/$defs/damper"}
      driver:
        type: object
        additionalProperties: false
        required: [time_constant_s]
        properties:
          time_constant_s: {type: number, exclusiveMinimum: 0, maximum: 1}
      force_dynamics:
        type: object
        additionalProperties: false
        required: [natural_frequency_rad_s, damping_ratio, dc_gain]
        properties:
          natural_frequency_rad_s: {type: number, exclusiveMinimum: 0, maximum: 100000}
          damping_ratio: {type: number, exclusiveMinimum: 0, maximum: 10}
          dc_gain: {$ref: "#/$defs/positive"}
      thermal:
        type: object
        additionalProperties: false
        required: [heat_capacity_J_K, thermal_resistance_K_W, coil_resistance_ohm, coil_temp_coeff_1_K,
                   ambient_C, reference_C, yield_temp_coeff_1_K, viscous_temp_coeff_1_K, yield_floor]
        properties:
          heat_capacity_J_K: {$ref: "#/$defs/positive"}
          thermal_resistance_K_W: {$ref: "#/$defs/positive"}
          coil_resistance_ohm: {$ref: "#/$defs/nonnegative"}
          coil_temp_coeff_1_K: {type: number, minimum: 0, maximum: 0.1}
          ambient_C: {type: number, minimum: -60, maximum: 200}
          reference_C: {type: number, minimum: -60, maximum: 200}
          yield_temp_coeff_1_K: {type: number, minimum: 0, maximum: 0.1}
          viscous_temp_coeff_1_K: {type: number, minimum: 0, maximum: 0.2}
          yield_floor: {type: number, minimum: 0, maximum: 1}
      sensors:
        type: object
        additionalProperties: false
        required: [rate_Hz, force_noise_N, force_offset_N, encoder_resolution_m, velocity_cutoff_Hz]
        properties:
          rate_Hz: {type: number, minimum: 10, maximum: 100000}
          force_noise_N: {$ref: "#/$defs/nonnegative"}
          force_offset_N: {type: number}
          encoder_resolution_m: {type: number, minimum: 0, maximum: 0.01}
          velocity_cutoff_Hz: {$ref: "#/$defs/frequency"}
      integration:
        type: object
        additionalProperties: false
        required: [max_step_s, max_travel_m]
        properties:
          max_step_s: {type: number, exclusiveMinimum: 0, maximum: 0.01}
          max_travel_m: {type: number, exclusiveMinimum: 0, maximum: 0.001}

  calibration:
    type: object
    additionalProperties: false
    required: [parameters, bound_factor, max_duration_s, max_nfev, tolerance, starts]
    properties:
      parameters:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [alpha_a, alpha_b, c0_a, c0_b, c1_a, c1_b, k0, k1, f0, gamma, beta, A, n, i_sat]}
      bound_factor: {type: number, exclusiveMinimum: 1}
      max_duration_s: {type: number, exclusiveMinimum: 0, maximum: 3600}
      max_nfev: {type: integer, minimum: 1, maximum: 10000}
      tolerance: {type: number, exclusiveMinimum: 0, maximum: 0.1}
      starts: {type: array, minItems: 1, items: {$ref: "#/$defs/damper_overrides"}}

  protocol:
    type: object
    additionalProperties: false
    required: [sine, current_steps, heating, conditions]
    properties:
      sine:
        type: object
        additionalProperties: false
        required: [frequencies_Hz, peak_speeds_m_s, amplitude_mm, currents_A, cycles, ramp_cycles]
        properties:
          frequencies_Hz: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/frequency"}}
          peak_speeds_m_s: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0, maximum: 2}}
          amplitude_mm: {oneOf: [{type: "null"}, {type: number, exclusiveMinimum: 0, maximum: 100}]}
          currents_A: {$ref: "#/$defs/currents"}
          cycles: {type: number, exclusiveMinimum: 0, maximum: 100}
          ramp_cycles: {type: number, minimum: 0, maximum: 10}
      current_steps:
        type: object
        additionalProperties: false
        required: [speeds_m_s, amplitude_mm, reversal_s, duration_s, levels_A, hold_s]
        properties:
          speeds_m_s:
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: number, exclusiveMinimum: 0, maximum: 2}
          amplitude_mm: {type: number, exclusiveMinimum: 0, maximum: 100}
          reversal_s: {type: number, exclusiveMinimum: 0, maximum: 1}
          duration_s: {type: number, exclusiveMinimum: 0, maximum: 600}
          levels_A: {$ref: "#/$defs/currents"}
          hold_s: {type: array, minItems: 2, maxItems: 2, items: {type: number, exclusiveMinimum: 0, maximum: 10}}
      heating:
        type: object
        additionalProperties: false
        required: [current_A, duration_s, frequency_Hz, peak_speed_m_s]
        properties:
          current_A: {$ref: "#/$defs/current"}
          duration_s: {type: number, exclusiveMinimum: 0, maximum: 3600}
          frequency_Hz: {$ref: "#/$defs/frequency"}
          peak_speed_m_s: {type: number, exclusiveMinimum: 0, maximum: 2}
      conditions:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [room, hot]}

  characteristics:
    type: object
    additionalProperties: false
    required: [frequency_Hz, peak_speed_m_s, current_A, cycles, hot_reference_C]
    properties:
      frequency_Hz: {$ref: "#/$defs/frequency"}
      peak_speed_m_s: {type: number, exclusiveMinimum: 0, maximum: 2}
      current_A: {$ref: "#/$defs/current"}
      cycles: {type: number, minimum: 1, maximum: 100}
      hot_reference_C: {type: number, minimum: -60, maximum: 200}

  figures:
    type: object
    additionalProperties: false
    required: [fig02_currents_A, fig02_frequency_Hz, fig05_currents_A, fig05_frequency_Hz, fig06_frequency_Hz,
               fig06_current_A, fig09_test, titles]
    properties:
      fig02_currents_A: {$ref: "#/$defs/currents"}
      fig02_frequency_Hz: {$ref: "#/$defs/frequency"}
      fig05_currents_A: {$ref: "#/$defs/currents"}
      fig05_frequency_Hz: {$ref: "#/$defs/frequency"}
      fig06_frequency_Hz: {$ref: "#/$defs/frequency"}
      fig06_current_A: {$ref: "#/$defs/current"}
      fig09_test: {type: string, minLength: 1}
      titles:
        type: object
        additionalProperties: false
        required: [fig11, fig12, fig14, fig15, fig16, fig17]
        properties:
          fig11: {type: string}
          fig12: {type: string}
          fig14: {type: string}
          fig15: {type: string}
          fig16: {type: string}
          fig17: {type: string}

  identification:
    type: object
    additionalProperties: false
    required: [data, decimate, training_kinds, train_fraction, validation_fraction, split_blocks,
               withheld_frequency_Hz, forward, hidden_study, linear_block, inverse, measured, validation]
    properties:
      data: {enum: [room, hot]}
      decimate: {type: integer, minimum: 1, maximum: 100}
      training_kinds:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [sine, current_steps]}
        contains: {const: sine}
      train_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      validation_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      withheld_frequency_Hz: {type: number, exclusiveMinimum: 0}
      split_blocks: {type: integer, minimum: 1, maximum: 100}
      forward:
        type: object
        additionalProperties: false
        required: [n_hidden, seed, one_step, free_run_start, free_run]
        properties:
          n_hidden: {type: integer, minimum: 1, maximum: 200}
          seed: {type: integer, minimum: 0}
          one_step: {$ref: "#/$defs/lm_settings"}
          free_run_start: {enum: [static, one_step]}
          free_run: {$ref: "#/$defs/lm_settings"}
      hidden_study:
        type: object
        additionalProperties: false
        required: [sizes, decimate, free_run]
        properties:
          sizes: {type: array, minItems: 1, uniqueItems: true, items: {type: integer, minimum: 1, maximum: 200}}
          decimate: {type: integer, minimum: 1, maximum: 100}
          free_run: {$ref: "#/$defs/lm_settings"}
          seeds: {type: array, minItems: 1, uniqueItems: true, items: {type: integer, minimum: 0, maximum: 4294967295}}
      linear_block:
        type: object
        additionalProperties: false
        required: [settle_s, reversal_skip_s, speed_fraction, degree, orders]
        properties:
          settle_s: {type: number, minimum: 0, maximum: 1}
          reversal_skip_s: {type: number, minimum: 0, maximum: 1}
          speed_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
          degree: {type: integer, minimum: 0, maximum: 6}
          orders:
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: integer, minimum: 1, maximum: 6}
            contains: {const: 2}
      inverse:
        type: object
        additionalProperties: false
        required: [n_hidden, seed, profile_seed, levels_A, hold_s, one_step, free_run]
        properties:
          n_hidden: {type: integer, minimum: 1, maximum: 200}
          seed: {type: integer, minimum: 0}
          profile_seed: {type: integer, minimum: 0}
          levels_A: {type: array, minItems: 2, maxItems: 2, items: {$ref: "#/$defs/current"}}
          hold_s: {type: array, minItems: 2, maxItems: 2, items: {type: number, exclusiveMinimum: 0, maximum: 10}}
          one_step: {$ref: "#/$defs/lm_settings"}
          free_run: {$ref: "#/$defs/lm_settings"}
      measured:
        type: object
        additionalProperties: false
        required: [sample_time_s]
        properties:
          sample_time_s: {type: number, exclusiveMinimum: 0, maximum: 1}
      validation:
        type: object
        additionalProperties: false
        required: [peak_speed_m_s]
        properties:
          peak_speed_m_s: {$ref: "#/$defs/positive"}

  identification_study:
    type: object
    additionalProperties: false
    required: [protocol, training_kinds, structures]
    properties:
      protocol:
        type: object
        additionalProperties: false
        required: [duration_s, ramp_s, strokes, currents]
        properties:
          duration_s: {type: number, exclusiveMinimum: 0, maximum: 600}
          ramp_s: {type: number, minimum: 0, maximum: 60}
          strokes:
            type: object
            minProperties: 1
            propertyNames: {pattern: "^[a-z0-9_]+$"}
            additionalProperties:
              type: object
              additionalProperties: false
              required: [kind]
              properties:
                kind: {enum: [sine, constant_speed, random]}
                amplitude_mm: {type: number, exclusiveMinimum: 0, maximum: 100}
                frequency_Hz: {type: number, exclusiveMinimum: 0, maximum: 50}
                speed_m_s: {type: number, exclusiveMinimum: 0, maximum: 2}
                reversal_s: {type: number, exclusiveMinimum: 0, maximum: 10}
                rms_mm: {type: number, exclusiveMinimum: 0, maximum: 50}
                band_Hz: {type: array, minItems: 2, maxItems: 2, items: {type: number, exclusiveMinimum: 0, maximum: 50}}
          currents:
            type: object
            minProperties: 1
            propertyNames: {pattern: "^[a-z0-9_]+$"}
            additionalProperties:
              type: object
              additionalProperties: false
              required: [kind, range_A]
              properties:
                kind: {enum: [steps, multisine]}
                range_A: {type: array, minItems: 2, maxItems: 2, items: {$ref: "#/$defs/current"}}
                hold_s: {type: array, minItems: 2, maxItems: 2, items: {type: number, exclusiveMinimum: 0, maximum: 10}}
                band_Hz: {type: array, minItems: 2, maxItems: 2, items: {type: number, exclusiveMinimum: 0, maximum: 500}}
                lines: {type: integer, minimum: 1, maximum: 1000}
      training_kinds:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [sine, current_steps, informative]}
        contains: {const: informative}
      structures:
        type: object
        additionalProperties: false
        required: [decimate, seed, weighted, one_step, free_run, narx, latent, gru]
        properties:
          decimate: {type: integer, minimum: 1, maximum: 100}
          seed: {type: integer, minimum: 0}
          weighted: {type: boolean}
          one_step: {$ref: "#/$defs/lm_settings"}
          free_run: {$ref: "#/$defs/lm_settings"}
          narx:
            type: object
            additionalProperties: false
            required: [exogenous_lags, output_lags, n_hidden]
            properties:
              exogenous_lags: {type: array, minItems: 1, uniqueItems: true, items: {type: integer, minimum: 1, maximum: 20}}
              output_lags: {type: array, minItems: 1, uniqueItems: true, items: {type: integer, minimum: 1, maximum: 20}}
              n_hidden: {type: array, minItems: 1, uniqueItems: true, items: {type: integer, minimum: 1, maximum: 200}}
          latent:
            type: object
            additionalProperties: false
            required: [exogenous_lags, latent_states, n_hidden]
            properties:
              exogenous_lags: {type: array, minItems: 1, uniqueItems: true, items: {type: integer, minimum: 1, maximum: 20}}
              latent_states: {type: array, minItems: 1, uniqueItems: true, items: {type: integer, minimum: 1, maximum: 10}}
              n_hidden: {type: array, minItems: 1, uniqueItems: true, items: {type: integer, minimum: 1, maximum: 200}}
          gru:
            type: object
            additionalProperties: false
            required: [hidden, window, epochs, learning_rate, check_every]
            properties:
              hidden: {type: array, minItems: 1, uniqueItems: true, items: {type: integer, minimum: 1, maximum: 512}}
              window: {type: integer, minimum: 2, maximum: 100000}
              epochs: {type: integer, minimum: 1, maximum: 100000}
              learning_rate: {type: number, exclusiveMinimum: 0, maximum: 1}
              check_every: {type: integer, minimum: 1, maximum: 100000}

  control:
    type: object
    additionalProperties: false
    required: [gains, law, rate_Hz, rate_study, lower_levels]
    properties:
      gains:
        type: object
        additionalProperties: false
        required: [k0, k1, k2]
        properties: {k0: {$ref: "#/$defs/positive"}, k1: {$ref: "#/$defs/positive"}, k2: {$ref: "#/$defs/positive"}}
      law:
        type: object
        additionalProperties: false
        required: [form, output_gain]
        properties:
          form: {enum: [corrected, printed]}
          output_gain: {enum: [corrected, printed]}
      rate_Hz: {type: number, minimum: 100, maximum: 1000000}
      lower_levels:
        type: object
        additionalProperties: false
        required: [heaviside, inverse_pi, cascade_1kHz]
        properties:
          heaviside: {type: object, additionalProperties: false, properties: {}}
          cascade_1kHz:
            type: object
            additionalProperties: false
            required: [rate_Hz]
            properties:
              rate_Hz: {type: number, minimum: 100, maximum: 1000000}
          inverse_pi:
            type: object
            additionalProperties: false
            required: [driver_time_constant_s, crossover_plant_phase_deg, phase_margin_deg]
            properties:
              driver_time_constant_s: {type: number, exclusiveMinimum: 0, maximum: 1}
              crossover_plant_phase_deg: {type: number, exclusiveMinimum: -180, exclusiveMaximum: 0}
              phase_margin_deg: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 90}
      rate_study:
        type: object
        additionalProperties: false
        required: [rates_Hz, reference_amplitude_N, reference_frequency_Hz, duration_s, settle_s]
        properties:
          rates_Hz: {type: array, minItems: 1, uniqueItems: true, items: {type: number, minimum: 100, maximum: 1000000}}
          reference_amplitude_N: {$ref: "#/$defs/positive"}
          reference_frequency_Hz: {$ref: "#/$defs/frequency"}
          duration_s: {type: number, exclusiveMinimum: 0, maximum: 100}
          settle_s: {type: number, minimum: 0, maximum: 100}

  simulation:
    type: object
    additionalProperties: false
    required: [network_update, band_limit, observer_pole_factor, current_range_A, percent_base_N, noise_N,
               record_every, motion, references, five_frequency]
    properties:
      network_update: {enum: [delay_line, hold]}
      band_limit: {type: boolean}
      observer_pole_factor: {type: number, exclusiveMinimum: 0, maximum: 20}
      current_range_A: {type: array, minItems: 2, maxItems: 2, items: {$ref: "#/$defs/current"}}
      percent_base_N: {$ref: "#/$defs/positive"}
      noise_N: {$ref: "#/$defs/nonnegative"}
      record_every: {type: integer, minimum: 1, maximum: 1000}
      motion:
        type: object
        additionalProperties: false
        required: [peak_speed_m_s, max_stroke_m, leads_ms]
        properties:
          peak_speed_m_s: {type: number, exclusiveMinimum: 0, maximum: 2}
          max_stroke_m: {type: number, exclusiveMinimum: 0, maximum: 0.5}
          leads_ms: {type: array, minItems: 1, uniqueItems: true, items: {type: number, minimum: 0, maximum: 1000}}
      references:
        type: object
        minProperties: 1
        additionalProperties:
          type: object
          required: [kind, amplitude_N, duration_s, settle_s]
          properties:
            kind: {enum: [sine, composite]}
            amplitude_N: {$ref: "#/$defs/positive"}
            frequency_Hz: {$ref: "#/$defs/frequency"}
            offset_N: {type: number}
            frequencies_Hz: {type: array, minItems: 2, maxItems: 2, items: {$ref: "#/$defs/frequency"}}
            duration_s: {type: number, exclusiveMinimum: 0, maximum: 100}
            settle_s: {type: number, minimum: 0, maximum: 100}
          additionalProperties: false
          if: {properties: {kind: {const: sine}}}
          then: {required: [frequency_Hz]}
          else: {required: [offset_N, frequencies_Hz]}
      five_frequency:
        type: object
        additionalProperties: false
        required: [frequencies_Hz, amplitude_N, cycles, settle_cycles]
        properties:
          frequencies_Hz: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/frequency"}}
          amplitude_N: {$ref: "#/$defs/positive"}
          cycles: {type: number, exclusiveMinimum: 0, maximum: 100}
          settle_cycles: {type: number, minimum: 0, maximum: 100}

  seat:
    type: object
    additionalProperties: false
    required: [rig, base_motion, vehicle, smc, sensors, project_desired, demand_definition, passive, reference_filter_Hz,
               desired_lag_s,
               record_every,
               roads, table_roads, fig16_road, fig17_road, temperature_sweep]
    properties:
      rig:
        type: object
        additionalProperties: false
        required: [mass_kg, natural_frequency_Hz, parasitic_damping_Ns_m]
        properties:
          mass_kg: {type: number, exclusiveMinimum: 0, maximum: 500}
          natural_frequency_Hz: {type: number, exclusiveMinimum: 0, maximum: 20}
          parasitic_damping_Ns_m: {$ref: "#/$defs/nonnegative"}
      base_motion: {enum: [vehicle, direct]}
      vehicle:
        type: object
        additionalProperties: false
        required: [body_mass_kg, wheel_mass_kg, suspension_stiffness_N_m, suspension_damping_Ns_m, tyre_stiffness_N_m]
        properties:
          body_mass_kg: {$ref: "#/$defs/positive"}
          wheel_mass_kg: {$ref: "#/$defs/positive"}
          suspension_stiffness_N_m: {$ref: "#/$defs/positive"}
          suspension_damping_Ns_m: {$ref: "#/$defs/nonnegative"}
          tyre_stiffness_N_m: {$ref: "#/$defs/positive"}
      smc:
        type: object
        additionalProperties: false
        required: [gains, f_max_N, surface, switching]
        properties:
          gains:
            type: object
            additionalProperties: false
            required: [lam, eps, kbar]
            properties:
              lam: {$ref: "#/$defs/positive"}
              eps: {$ref: "#/$defs/positive"}
              kbar: {$ref: "#/$defs/positive"}
              k_init: {$ref: "#/$defs/nonnegative"}
              k_min: {$ref: "#/$defs/nonnegative"}
              barrier_scale: {$ref: "#/$defs/positive"}
          f_max_N: {$ref: "#/$defs/positive"}
          surface: {enum: [absolute, relative]}
          switching: {enum: [sign, smooth]}
      sensors: {enum: [measured, ideal]}
      project_desired: {type: boolean}
      demand_definition: {enum: [raw, projected, shaped]}
      passive:
        type: object
        additionalProperties: false
        required: [sweep_currents_A, fixed_criterion]
        properties:
          sweep_currents_A: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/current"}}
          fixed_criterion: {enum: [room_mean_wk_rms, mean_wk_rms]}
      reference_filter_Hz: {type: number, exclusiveMinimum: 0, maximum: 5000}
      desired_lag_s: {type: number, minimum: 0, maximum: 1}
      record_every: {type: integer, minimum: 1, maximum: 1000}
      roads:
        type: object
        minProperties: 1
        additionalProperties:
          type: object
          required: [kind, duration_s, settle_s]
          properties:
            kind: {enum: [sine, iso8608, bumps]}
            duration_s: {type: number, exclusiveMinimum: 0, maximum: 600}
            settle_s: {type: number, minimum: 0, maximum: 600}
            frequency_Hz: {$ref: "#/$defs/frequency"}
            amplitude_m: {type: number, exclusiveMinimum: 0, maximum: 0.5}
            ramp_s: {type: number, minimum: 0, maximum: 600}
            speed_m_s: {type: number, exclusiveMinimum: 0, maximum: 60}
            gd_n0_m3: {type: number, exclusiveMinimum: 0, maximum: 0.1}
            speed_km_h: {type: number, exclusiveMinimum: 0, maximum: 200}
            heights_m: {type: array, minItems: 1, items: {type: number, minimum: -0.5, maximum: 0.5}}
            length_m: {$ref: "#/$defs/positive"}
            spacing_m: {$ref: "#/$defs/positive"}
            start_m: {$ref: "#/$defs/nonnegative"}
          additionalProperties: false
      table_roads: {type: array, minItems: 1, uniqueItems: true, items: {type: string}}
      fig16_road: {type: string}
      fig17_road: {type: string}
      temperature_sweep:
        type: object
        additionalProperties: false
        required: [road, steps]
        properties:
          road: {type: string}
          steps: {type: integer, minimum: 2, maximum: 50}

  monte_carlo:
    type: object
    additionalProperties: false
    required: [seeds, seeds_per_shard, batch_runs, parameter_inflation, confidence]
    properties:
      seeds: {type: integer, minimum: 1, maximum: 10000000}
      seeds_per_shard: {type: integer, minimum: 1, maximum: 10000000}
      batch_runs: {type: integer, minimum: 1, maximum: 4096}
      parameter_inflation: {enum: [autocorrelation, none]}
      confidence: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}

  recordings:
    type: object
    additionalProperties: false
    required: [units, conditions, views, identification_views, simulation_views, seat_views]
    properties:
      units:
        type: object
        minProperties: 1
        additionalProperties: {type: string, minLength: 1}
      conditions:
        type: array
        items: {type: string}
        uniqueItems: true
      views: {$ref: "#/$defs/recording_views"}
      identification_views: {$ref: "#/$defs/recording_views"}
      simulation_views: {$ref: "#/$defs/recording_views"}
      seat_views: {$ref: "#/$defs/recording_views"}
