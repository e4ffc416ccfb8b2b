"""Generic manipulation of articulated parts (drawers, cabinet and microwave doors): the
planning scene of a perceived part, a grasp on its handle, opening and closing it along its
hypothesised joint while re-sensing it, and the sensors of Opened/Closed."""
