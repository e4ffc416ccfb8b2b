# Close an articulated part left open, taking hold where the affordance memory's
# demonstration of ``task`` did (issue 17): retrieve, transfer, take the part whose handle is
# nearest the transferred contact with the demonstration's joint (perceiveAffordance), grasp
# it and push it closed compliantly (closeArticulated); let go and go home.  Recovery as in
# trees/close_drawer.yaml.
subtree: close_from_memory
params: [task, what]
tree:
  sequence:
    name: close from memory and go home
    children:
      - fallback:
          name: close or abort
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
                      - action: closeArticulated(part, gripper, pose2, pose3, traj2)
            - sequence:
                name: abort unclosed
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
                        - action: moveTo(gripper, pose4, home, traj4)
                  - retry:
                      times: 3
                      name: retreat home
                      child: {include: {file: ../../subtrees/safe_retreat.yaml}}
            - skill: abort
              in: {message: "'returning home failed after the part was closed'"}
