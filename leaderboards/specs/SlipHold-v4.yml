# Benchmark spec of softgrasp/SlipHold-v4 (read by softgrasp_gym.leaderboard.load_spec).
# spec_version is bumped whenever anything below changes; env_version ties it to the env.
spec_version: 1
env_id: softgrasp/SlipHold-v4
env_version: 4
env_options: {}            # the task's defaults: SlipHold-v3 with pulls of 7.5-15 N and sags to 40-55 % of nominal
root_seed: 20261220        # episode seeds: numpy SeedSequence(root_seed).spawn(episodes); never used in development
episodes: 200              # as v2's: 95 % intervals of about +-6 points at 80 %
object_split:
  name: held-by-top-grasp  # the objects the scripted top grasp lifts (SlipHold's default set)
  objects: [cylinder_rough, handle_sphere_rough, handle_cylinder_rough]
metrics:
  success_rate: {direction: higher, kind: rate}
  drop_rate: {direction: lower, kind: rate}
  crush_rate: {direction: lower, kind: rate}
  mean_effort: {direction: lower, kind: mean}
  mean_return: {direction: higher, kind: mean}
primary: success_rate
