# Put the held ``obj`` on ``surface`` and go home (the put-on-the-shelf trees).  The place is
# planned twice at most, each time from where the arm stands now (a failed carry stops it on
# the way); home by the planned motion or, failing that, by safe retreats.  Aborts with
# ``unplaced`` or ``unhomed``.
subtree: place_and_go_home
params: [obj, surface, unplaced, unhomed]
tree:
  sequence:
    children:
      - fallback:
          name: place the object or abort
          children:
            - retry:
                times: 2
                name: place
                child:
                  sequence:
                    children:
                      - skill: currentPose     # where a failed carry stopped the arm
                        out: {pose: pose2}
                      - action: place(obj, surface, gripper, pose2, pose3, traj2, lower2, retreat2)
            - skill: abort
              in: {message: unplaced}
      - fallback:
          name: go home or abort
          children:
            - action: moveTo(gripper, pose3, home, traj3)
            - retry:
                times: 3
                name: retreat home
                child: {include: {file: safe_retreat.yaml}}
            - skill: abort
              in: {message: unhomed}
