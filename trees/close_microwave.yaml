# Close the microwave door left open (worlds/microwave_open.yaml: 50-80 deg), then go home:
# trees/close_cabinet.yaml with its world, triggers and messages changed.  The camera looks
# from either side of the arm for the leaf's handle (the side
# the open door faces sees it); the detector measures the leaf's turn from the cabinet's front
# (skills/perception/articulated_open.py).  The closed hand pushes the leaf's outer face near
# its free edge back round its hinge until the door meets its stop (pushClosed of
# domains/adl.yaml, skills/manipulation/push.py); the door is then sensed closed.  A push that
# ends short (a stroke, a failed verify) first backs the hand off the leaf it touches (a safe
# retreat may not touch it) and looks again: closed after all, or on to the next attempt,
# which senses the part where it stands (sensePart: a safe retreat clears the world model,
# and a door a few degrees ajar detected afresh would look closed).
# The pushing is trees/subtrees/close_hinged.yaml (shared with get_mug_from_cabinet.yaml).
# Recovery as in open_cabinet.yaml: every attempt starts from a safe pose, perception is
# retried on its own, three attempts re-perceive (a door the last push moved is sensed where
# it stands), replan and push again; each phase aborts with its own reason; the cleanup opens
# the gripper and clears the allowed contacts whatever happens.
task: close_microwave
description: Close the microwave door that was left open, pushing it shut.
triggers: ["close the microwave", "close microwave", "shut the microwave",
           "close the microwave door", "please close the microwave"]
domain: ../domains/adl.yaml
world: ../worlds/microwave_open.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: close microwave safely
    child:
      sequence:
        name: close microwave and go home
        children:
          - fallback:
              name: find the door or abort
              children:
                - sequence:
                    children:
                      - include: {file: subtrees/safe_retreat.yaml, name: start safe}
                      - retry:
                          times: 2
                          name: perceive
                          child: {include: {file: subtrees/find_open_door.yaml}}
                - sequence:
                    name: abort unfound
                    children:
                      - fallback:
                          children:
                            - retry:
                                times: 2
                                child: {include: {file: subtrees/safe_retreat.yaml}}
                            - wait: 0
                      - skill: abort
                        in: {message: "'the microwave door could not be closed'"}
          - include:
              file: subtrees/close_hinged.yaml
              params: {what: "'the microwave door could not be closed'"}
    finally:
      sequence:
        name: reset gripper and contacts
        children:
          - skill: openGripper
            in: {gripper: gripper}
          - skill: clearAllowedContacts
