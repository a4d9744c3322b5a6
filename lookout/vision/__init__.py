"""Vision: model building, the person detector and appearance embedders."""
