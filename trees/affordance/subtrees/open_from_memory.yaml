# Open an articulated part the way the affordance memory's demonstration of ``task`` did
# (issue 17): retrieve the demonstration most like what the camera sees, transfer its contact
# and direction, take the part whose handle is nearest the contact with the demonstration's
# joint (perceiveAffordance), grasp it and follow it compliantly to ``slide`` m or ``swing``
# deg (followAffordance); let go and go home.  Recovery as in trees/open_drawer.yaml: every
# attempt starts from a safe pose and retrieves again (a part left half open is seen so),
# each phase aborts with its own reason.
subtree: open_from_memory
params: [task, what, slide, swing]
tree:
  sequence:
    name: open from memory and go home
    children:
      - fallback:
          name: open or abort
          children:
            - retry:
                times: 3
                name: attempts
                child:
                  sequence:
                    name: attempt
                    children:
                      - include: {file: ../../subtrees/safe_retreat.yaml, name: start safe}
                      - retry:
                          times: 2
                          name: retrieve and transfer
                          child:
                            action: perceiveAffordance(task, affordance, part)
                      - action: grasp(part, gripper, home, pose2, traj1)
                      - action: followAffordance(part, gripper, pose2, pose3, traj2, slide, swing)
            - sequence:
                name: abort unopened
                children:
                  - fallback:
                      children:
                        - retry:
                            times: 2
                            child: {include: {file: ../../subtrees/safe_retreat.yaml}}
                        - wait: 0
                  - skill: abort
                    in: {message: what}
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
                              - action: letGoPart(part, gripper, pose3, pose4, here, traj3, 0.02)
                        - action: moveTo(gripper, pose4, home, traj4)
                  - retry:
                      times: 3
                      name: retreat home
                      child: {include: {file: ../../subtrees/safe_retreat.yaml}}
            - skill: abort
              in: {message: "'returning home failed after the part was opened'"}
