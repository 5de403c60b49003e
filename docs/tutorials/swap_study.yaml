# netsim sweep docs/tutorials/swap_study.yaml --out out/swap
# The rear relay valve of the bobtail swapped; full application (FMVSS 121 apply) only.
base: bobtail
scenario: full-application          # full pedal at t = 0.05 s, 1 s
variants:
  named:
    stock: {}                       # the R-12 class relay of layouts/bobtail.py
    crack_8psi:
      relay: {type: RelayValve, params: {crack_pressure: 8 psi, viscous: 1500.0}}
    high_capacity:
      relay: {type: RelayValve, params: {inlet_seat_diameter: 28 mm, inlet_port_area: 285 mm^2,
                                         exhaust_seat_diameter: 24 mm, exhaust_port_area: 250 mm^2, viscous: 1500.0}}
    undersized:
      relay: {type: RelayValve, params: {inlet_port_area: 50 mm^2, exhaust_port_area: 50 mm^2, viscous: 1500.0}}
metrics:
  t60_rear: {time_to: {signal: chamber_rl.p, level: 60 psig, start: 0.05}}
  t60_front: {time_to: {signal: chamber_fl.p, level: 60 psig, start: 0.05}}
  p_end_rear: {final: chamber_rl.p}
  air: {air_consumed: {tanks: [wet_tank, primary_tank, secondary_tank]}}
plot: {metric: t60_rear, parameter: variant}
traces: [chamber_rl.p]
