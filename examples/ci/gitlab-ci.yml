# .gitlab-ci.yml: GitLab reads the JUnit XML into the merge request's test report.
validate:
  image: python:3.12
  script:
    - python -m pip install ecompass
    - ecompass validate --junit results.xml
  artifacts:
    when: always
    reports:
      junit: results.xml
