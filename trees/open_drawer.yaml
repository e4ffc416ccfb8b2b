# Open the top drawer of a chest (worlds/drawer.yaml) by 30 cm (70 deg, had it been hinged),
# then let go and go home.
# Everything task-specific is here and in the world file; the skills are generic
# (detect_part, updatePartScene, grasp / openArticulated / letGoPart of domains/adl.yaml).
# Recovery as in open_door.yaml: every attempt starts from a safe pose, perception is retried
# on its own, three attempts re-perceive (a drawer left half open is seen open), replan and
# re-grasp; once it is open, letting go falls back to a plain retreat; each phase aborts with
# its own reason; the cleanup opens the gripper and clears the allowed contacts whatever
# happens.
task: open_drawer
description: Open the top drawer of a chest toward the robot by 30 cm.
triggers: ["open the drawer", "open drawer", "open the top drawer", "please open the drawer"]
domain: ../domains/adl.yaml
world: ../worlds/drawer.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: open drawer safely
    child:
      sequence:
        name: open drawer and go home
        children:
          - fallback:
              name: open drawer or abort
              children:
                - retry:
                    times: 3
                    name: attempts
                    child:
                      sequence:
                        name: attempt
                        children:
                          - include: {file: subtrees/safe_retreat.yaml, name: start safe}
                          - retry:
                              times: 3
                              name: perceive
                              child:
                                skill: detect_part
                                in: {select: "'top'", joint: "'auto'"}
                                out: {part: part}
                          - skill: updatePartScene
                            in: {part: part}
                          - action: grasp(part, gripper, home, pose2, traj1)
                          - action: openArticulated(part, gripper, pose2, pose3, traj2, 0.30, 70)
                - sequence:
                    name: abort unopened
                    children:
                      - fallback:
                          children:
                            - retry:
                                times: 2
                                child: {include: {file: subtrees/safe_retreat.yaml}}
                            - wait: 0
                      - skill: abort
                        in: {message: "'the drawer could not be opened'"}
          - fallback:
              name: go home or abort
              children:
                - fallback:
                    name: let go and go home
                    children:
                      - sequence:
                          name: let go
                          children:
                            - fallback:
                                name: back off the handle
                                children:
                                  - action: letGoPart(part, gripper, pose3, pose4, here, traj3, 0.08)
                                  - action: letGoPart(part, gripper, pose3, pose4, here, traj3, 0.04)
                            - action: moveTo(gripper, pose4, home, traj4)
                      - retry:
                          times: 3
                          name: retreat home
                          child: {include: {file: subtrees/safe_retreat.yaml}}
                - skill: abort
                  in: {message: "'returning home failed after the drawer was opened'"}
    finally:
      sequence:
        name: reset gripper and contacts
        children:
          - skill: openGripper
            in: {gripper: gripper}
          - skill: clearAllowedContacts
