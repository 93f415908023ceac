# Benchmark spec of softgrasp/DualArmRecovery-v0 on everyday objects (read by softgrasp_gym.leaderboard.load_spec;
# entries run by `python scripts/dual_arm_leaderboard.py run`, softgrasp_gym.agents.recovery_evaluation).
# spec_version is bumped whenever anything below changes; env_version ties it to the env.
# Averta et al. 2021's second arm: every episode is also played without recovery (its twin) for
# its true class; the conditional metrics count only the episodes they apply to (n in the results).
spec_version: 1
env_id: softgrasp/DualArmRecovery-v0
env_version: 0
env_options: {scenario: weak_closure, mass_range: [0.2, 0.7]}   # the paper's everyday protocol: failures by weak closure, 200-700 g
root_seed: 20261413        # episode seeds: numpy SeedSequence(root_seed).spawn(episodes)
episodes: 100
object_split:
  name: everyday-lifted    # the everyday objects the holder lifts (apple, box, saucepan: 0 of 6 lifts by the top grasp on the arm)
  objects: [everyday_sauce_bottle_smooth, everyday_tennis_ball_rough, everyday_squeeze_tube_smooth, everyday_mug_smooth, everyday_water_bottle_smooth, everyday_food_box_rough, everyday_shampoo_bottle_smooth, everyday_lshape_rough, everyday_lshape_smooth]
metrics:
  success_rate: {direction: higher, kind: rate}            # held, never on the table, at the end
  online_accuracy: {direction: higher, kind: rate}         # the announced slip class (or none) vs the twin's class; paper 75 % (everyday)
  regrasp_rate: {direction: higher, kind: rate}            # regrasped, among the twin's failures
  regrasp_correct_rate: {direction: higher, kind: rate}    # regrasped, among correctly classified failures; paper 85 % (everyday)
  regrasp_central_rate: {direction: higher, kind: rate}    # ... central slips; paper 80 %
  regrasp_lateral_rate: {direction: higher, kind: rate}    # ... lateral slips; paper 94 %
  false_intervention_rate: {direction: lower, kind: rate}  # the helper left home, among the twin's successes
  trigger_to_contact_s: {direction: lower, kind: mean}     # trigger to the helper's first touch; paper ~1.5 s
primary: success_rate
