name: bell
