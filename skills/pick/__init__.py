"""Pick-and-place of free upright objects (issue 16): the planning scene of a table top, the
side grasp and lift (isPickPossible), the object in the hand (holdPicked), the place motion
(isPlacePossible), letting go (releasePlaced) and the sensor of Placed(obj, surface)."""
