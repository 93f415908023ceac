# Benchmark spec of softgrasp/DualArmRecovery-v1, DualArmRecovery-v0's task on physics v2 (the compliant pads)
# (read by softgrasp_gym.leaderboard.load_spec;
# entries run by `python scripts/dual_arm_leaderboard.py run`, softgrasp_gym.agents.recovery_evaluation).
# spec_version is bumped whenever anything below changes; env_version ties it to the env.
# Averta et al. 2021's second arm: every episode is also played without recovery (its twin) for
# its true class; the conditional metrics count only the episodes they apply to (n in the results).
spec_version: 1
env_id: softgrasp/DualArmRecovery-v1
env_version: 1
env_options: {}            # the task's defaults: two Panda-like arms, averta17 glove, none / weak closure / sag + pull
root_seed: 20261718        # episode seeds: numpy SeedSequence(root_seed).spawn(episodes); never used in development
episodes: 100
object_split:
  name: handles-lifted     # the paper's handles the holder's grasp lifts (the smooth sphere slips out)
  objects: [handle_sphere_rough, handle_cylinder_rough, handle_cylinder_smooth]
metrics:
  success_rate: {direction: higher, kind: rate}            # held, never on the table, at the end
  online_accuracy: {direction: higher, kind: rate}         # the announced slip class (or none) vs the twin's class; paper ~78 %
  regrasp_rate: {direction: higher, kind: rate}            # regrasped, among the twin's failures
  regrasp_correct_rate: {direction: higher, kind: rate}    # regrasped, among correctly classified failures; paper ~87 %
  regrasp_central_rate: {direction: higher, kind: rate}    # ... central slips; paper 80 %
  regrasp_lateral_rate: {direction: higher, kind: rate}    # ... lateral slips; paper 94 %
  false_intervention_rate: {direction: lower, kind: rate}  # the helper left home, among the twin's successes
  trigger_to_contact_s: {direction: lower, kind: mean}     # trigger to the helper's first touch; paper ~1.5 s
primary: success_rate
