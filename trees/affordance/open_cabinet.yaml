# "open the cabinet" from the affordance memory (issue 17): the same task as trees/open_cabinet.yaml,
# with the part, its joint and the opening taken from the retrieved demonstration instead of
# the detector's rules; pulled part of the way (35 deg), then pushed on from behind its leaf to
# 72 deg (subtrees/swing_open_from_memory.yaml) (run: adl-exec run "open the cabinet" --trees trees/affordance).
task: affordance_open_cabinet
description: Open the cabinet the way the most similar demonstration in the affordance memory did.
triggers: ["open the cabinet", "open cabinet"]
domain: ../../domains/adl.yaml
world: ../../worlds/cabinet.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: open the cabinet from memory, safely
    child:
      include:
        file: subtrees/swing_open_from_memory.yaml
        params: {task: "'open the cabinet'", what: "'the cabinet could not be opened'",
                 swing: 72}
    finally:
      sequence:
        name: reset gripper and contacts
        children:
          - skill: openGripper
            in: {gripper: gripper}
          - skill: clearAllowedContacts
