# Self-feeding (thesis ch. 4 and 5.2.2): perceive the bowl, the spoon and the user's mouth,
# grasp the spoon, then for each bite: grabFood (dip, drag, roll, lift; the camera finds a view
# of the scoop, locates the spoon in the hand, then checks that food is on the spoon; scoop
# again if not), feedUser (a level transport with a hard tilt
# tolerance, then a slow jerk-limited approach to the mouth), wait for the user's "done" (or
# 10 s of sim time), traceBack into the bowl.  Finally the spoon is put back and the arm goes
# home.  The number of bites is the task parameter `bites` (default 3; --set bites=N): a meal
# is as many bites as it takes -- a bite starts only while the camera sees food in the bowl, and
# a bite that finds no food on the spoon, with the bowl then seen empty, ends the meal as done.
#
# A stop at any moment brakes the arm (the executive); the cleanup then backs the spoon away
# from the user, level and slowly, if the hand still holds it.
task: self_feeding
description: Feed the user three bites with a spoon, keeping the spoon level on the way.
triggers: ["feed me", "i am hungry", "i'm hungry", "help me eat", "feeding", "let me eat"]
domain: ../domains/adl.yaml
world: ../worlds/feeding.yaml
init: [Empty(gripper), At(gripper, home)]
params: {bites: 3}   # adl-exec run "feed me" --set bites=2
tree:
  cleanup:
    name: feed safely
    child:
      sequence:
        name: feed me
        children:
          - skill: lookAt
            in: {view: "'user'"}
          - retry:
              times: 3
              name: find the mouth
              child: {skill: detect_mouth, out: {mouth: mouth}}
          - skill: lookAt
            in: {view: "'table'"}
          - retry:
              times: 3
              name: estimate spoon pose
              child: {skill: detect_spoon_in_bowl, out: {spoon: spoon, bowl: bowl}}
          - skill: updateFeedingScene
            in: {bowl: bowl, mouth: mouth}
          - skill: lookAt                # from here on the camera watches the lifted spoon
            in: {view: "'scoop'"}
          - action: grasp(spoon, gripper, home, pose2, traj1)
          - skill: holdObject
            in: {grasp: pose2}
            out: {held: held}
          - repeat:
              times: $bites
              name: bites
              child:
                fallback:
                  name: a bite, or the meal is over
                  children:
                    - sequence:
                        name: bite
                        children:
                          - skill: lookAtBowl      # the view that sees most of the bowl
                            in: {bowl: bowl}         # (the arm over it hides it from some)
                          - skill: isFoodInBowl    # a depth frame of the bowl: food left?
                            in: {bowl: bowl, held: held}
                          - retry:
                              times: 5   # each retry turns the drag to another part of the bowl
                              name: grab food
                              child:
                                fallback:
                                  name: scoop, or put the spoon back and scoop again
                                  children:
                                    - sequence:
                                        name: scoop
                                        children:
                                          - skill: lookAt    # lookAtScoop may have turned it away
                                            in: {view: "'scoop'"}
                                          - action: grabFood(spoon, held, gripper, pose2, pose3, traj2, bowl)
                                    - sequence:
                                        name: spoon empty
                                        children:
                                          - skill: currentPose
                                            out: {pose: here}
                                          - skill: isDescentPossible
                                            in: {start: here, goal: pose2, held: held, bowl: bowl}
                                            out: {traj: back_in, end: pose2}   # the new wait pose
                                          - skill: execute
                                            in: {traj: back_in}
                                          - skill: fail    # not done: the retry scoops again
                                            in: {reason: "'no food seen on the spoon (empty, or hidden from every view); it is back in the food'"}
                          - action: feedUser(spoon, held, gripper, pose3, pose4, traj3, mouth)
                          - skill: waitForUser
                            in: {event: "'done'", timeout: 10.0}
                            out: {said: bite_taken}
                          - action: traceBack(spoon, held, gripper, pose4, pose2, pose3, pose2, traj4, bowl, mouth)   # pose2 becomes the wait pose over the food
                    - sequence:
                        name: the meal is over
                        children:
                          - condition: At(gripper, pose2)   # the bite failed before the spoon left the bowl
                          - skill: lookAtBowl
                            in: {bowl: bowl}
                          - skill: isBowlEmpty             # ... and the bowl is empty: done
                            in: {bowl: bowl, held: held}
          - action: release(spoon, gripper, pose2, pose6, traj5)
          - skill: releaseObject
          - action: moveTo(gripper, pose6, home, traj6)
    finally:
      sequence:
        name: leave the user safe
        children:
          - fallback:
              children:
                - sequence:
                    name: back the spoon away, level
                    children:
                      - condition: In(spoon, gripper)
                      - skill: currentPose
                        out: {pose: here}
                      - skill: isLevelRetreatPossible
                        in: {start: here, distance: 0.10, mouth: mouth}
                        out: {traj: away}
                      - skill: execute
                        in: {traj: away}
                - wait: 0
          - skill: clearAllowedContacts
