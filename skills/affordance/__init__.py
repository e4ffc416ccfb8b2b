"""The affordance memory (the second seed's system): demonstrations, retrieval, transfer."""
