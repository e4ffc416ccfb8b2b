# "open the microwave" from the affordance memory (issue 17): the same task as trees/open_microwave.yaml,
# with the part, its joint and the opening taken from the retrieved demonstration instead of
# the detector's rules; pulled part of the way (35 deg), then pushed on from behind its leaf to
# 72 deg (subtrees/swing_open_from_memory.yaml) (run: adl-exec run "open the microwave" --trees trees/affordance).
task: affordance_open_microwave
description: Open the microwave the way the most similar demonstration in the affordance memory did.
triggers: ["open the microwave", "open microwave"]
domain: ../../domains/adl.yaml
world: ../../worlds/microwave.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: open the microwave from memory, safely
    child:
      include:
        file: subtrees/swing_open_from_memory.yaml
        params: {task: "'open the microwave'", what: "'the microwave could not be opened'",
                 swing: 72}
    finally:
      sequence:
        name: reset gripper and contacts
        children:
          - skill: openGripper
            in: {gripper: gripper}
          - skill: clearAllowedContacts
