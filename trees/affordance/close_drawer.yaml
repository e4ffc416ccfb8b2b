# "close the drawer" from the affordance memory (issue 17): the same task as
# trees/close_drawer.yaml, with the part and its joint taken from the retrieved demonstration
# (run: adl-exec run "close the drawer" --trees trees/affordance).
task: affordance_close_drawer
description: Close the drawer left open, held where the most similar demonstration held it.
triggers: ["close the drawer", "close drawer", "shut the drawer"]
domain: ../../domains/adl.yaml
world: ../../worlds/drawer_open.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: close the drawer from memory, safely
    child:
      include:
        file: subtrees/close_from_memory.yaml
        params: {task: "'close the drawer'", what: "'the drawer could not be closed'"}
    finally:
      sequence:
        name: reset gripper and contacts
        children:
          - skill: openGripper
            in: {gripper: gripper}
          - skill: clearAllowedContacts
