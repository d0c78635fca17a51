"""What every environment shares: the base env and its frame-skip loop (:mod:`.env`), the scene
builder (:mod:`.scene`), collision geometry (:mod:`.geometry`), measured contact forces
(:mod:`.contacts`) and closed-loop runs outside gymnasium (:mod:`.rollout`)."""
