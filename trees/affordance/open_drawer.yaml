# "open the drawer" from the affordance memory (issue 17): the same task as trees/open_drawer.yaml,
# with the part, its joint and the opening taken from the retrieved demonstration instead of
# the detector's rules (run: adl-exec run "open the drawer" --trees trees/affordance).
task: affordance_open_drawer
description: Open the drawer the way the most similar demonstration in the affordance memory did.
triggers: ["open the drawer", "open drawer", "open the top drawer"]
domain: ../../domains/adl.yaml
world: ../../worlds/drawer.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: open the drawer from memory, safely
    child:
      include:
        file: subtrees/open_from_memory.yaml
        params: {task: "'open the drawer'", what: "'the drawer could not be opened'",
                 slide: 0.30, swing: 70}
    finally:
      sequence:
        name: reset gripper and contacts
        children:
          - skill: openGripper
            in: {gripper: gripper}
          - skill: clearAllowedContacts
