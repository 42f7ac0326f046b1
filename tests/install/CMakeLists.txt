# install test added later
