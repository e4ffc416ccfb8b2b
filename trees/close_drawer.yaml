# Close the top drawer of a chest (worlds/drawer_open.yaml: left open), then let go and go
# home.  The same generic skills and recovery as trees/open_drawer.yaml; the camera sees the
# drawer open (its front stands in front of the chest's), the arm pushes it back along its
# axis until the front is seen back at the chest's (or the drawer stops, at its closed stop).
# Everything task-specific is here and in the world file; the skills are generic
# (detect_part, updatePartScene, grasp / closeArticulated / letGoPart of domains/adl.yaml).
# Recovery as in open_door.yaml: every attempt starts from a safe pose, perception is retried
# on its own, three attempts re-perceive (a drawer left half open is seen open), replan and
# re-grasp; once it is closed, letting go falls back to a plain retreat; each phase aborts with
# its own reason; the cleanup opens the gripper and clears the allowed contacts whatever
# happens.
task: close_drawer
description: Close the top drawer of a chest that was left open.
triggers: ["close the drawer", "close drawer", "shut the drawer", "please close the drawer"]
domain: ../domains/adl.yaml
world: ../worlds/drawer_open.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: close drawer safely
    child:
      sequence:
        name: close drawer and go home
        children:
          - fallback:
              name: close drawer or abort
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
                          - action: closeArticulated(part, gripper, pose2, pose3, traj2)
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
                        in: {message: "'the drawer could not be closed'"}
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
                  in: {message: "'returning home failed after the drawer was closed'"}
    finally:
      sequence:
        name: reset gripper and contacts
        children:
          - skill: openGripper
            in: {gripper: gripper}
          - skill: clearAllowedContacts
