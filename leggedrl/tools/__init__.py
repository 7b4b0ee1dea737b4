"""After training: the policy outside training, export, play, video, evaluation, reports, studies."""
